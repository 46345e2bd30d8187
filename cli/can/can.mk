# cli/can/: `sparky-dyn can ...` (read by cli/cli.mk, which compiles every
# cli/can/*.c into sparky-dyn).  The sources include the firmware's generated
# packing code and parameter table by relative path (can_proto.c), so the
# objects also depend on those files.
CLI_CAN_FW_DEPS := $(wildcard firmware/core/*.h) firmware/core/fw_params.c firmware/proto/sparky_can.c \
                   firmware/proto/sparky_can.h cli/can/can.mk
$(patsubst cli/can/%.c,$(OBJ)/cli/can/%.o,$(wildcard cli/can/*.c)): $(CLI_CAN_FW_DEPS)
