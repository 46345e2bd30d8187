# cli/can/: `sparky-dyn can ...`, every cli/can/*.c compiled into sparky-dyn
# by cli/cli.mk (its objects depend on this file).  can_proto.c includes the
# firmware's generated packing code and parameter table by relative path;
# the generated header dependencies (DEPFLAGS) name those files too.
# CLI_CAN_CFLAGS and CLI_CAN_LDLIBS, set here, would add to its compile and
# link lines.
