# tests/firmware/: Check tests of the firmware core (fake hardware layer and
# fake clock), round trips of every message through the generated packing
# code, and the Linux port's transport logic over a socketpair.
#
#   make check-firmware   runs them against the double and the float
#                         (SPARKY_SINGLE) builds of the library and the core,
#                         compiles the core for the Cortex-M4F, and runs the
#                         host tools' end-to-end tests that need no bus
#                         (tests/firmware/test_can_cli.sh on sparky-dyn can)
FWT_BUILD := $(BUILD)/tests/firmware
FWT_OBJ := $(OBJ)/tests/firmware
FWT_CHECK_CFLAGS := $(shell pkg-config --cflags check 2>/dev/null)
FWT_CHECK_LIBS := $(or $(shell pkg-config --libs check 2>/dev/null),-lcheck -lsubunit -lrt -lm -pthread)
FWT_CFLAGS := $(FW_CFLAGS) -Itests/firmware -Ifirmware/port/linux $(FWT_CHECK_CFLAGS)
FWT_SRC_COMMON := tests/firmware/main.c tests/firmware/fake_hw.c tests/firmware/test_core.c tests/firmware/test_proto.c tests/firmware/test_sensors.c tests/firmware/test_closed.c \
                  tests/firmware/test_encode.c tests/firmware/test_store.c
FWT_SRC_D := $(FWT_SRC_COMMON) tests/firmware/test_port.c tests/firmware/test_sync.c
FWT_OBJ_D := $(patsubst tests/firmware/%.c,$(FWT_OBJ)/d/%.o,$(FWT_SRC_D))
FWT_OBJ_F := $(patsubst tests/firmware/%.c,$(FWT_OBJ)/f/%.o,$(FWT_SRC_COMMON))

$(FWT_OBJ)/d/%.o: tests/firmware/%.c
	@mkdir -p $(@D)
	$(CC) $(FWT_CFLAGS) -D_GNU_SOURCE -DFW_TEST_PORT $(DEPFLAGS) -c $< -o $@
$(FWT_OBJ)/f/%.o: tests/firmware/%.c
	@mkdir -p $(@D)
	$(CC) $(FWT_CFLAGS) -D_GNU_SOURCE -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(FWT_BUILD)/test_firmware: $(FWT_OBJ_D) $(FW_LINUX_A) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(FWT_CHECK_LIBS) -lm
$(FWT_BUILD)/test_firmware_f32: $(FWT_OBJ_F) $(FW_CORE_F32_A) $(FW_PROTO_A) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(FWT_CHECK_LIBS) -lm

# The core must compile for the Cortex-M4F as the MCU port builds it.
FWT_ARM_CC := arm-none-eabi-gcc
FWT_ARM_FLAGS := -std=c11 -O2 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -fno-math-errno \
                 -ffp-contract=off -ffunction-sections -fdata-sections \
                 $(filter -W%,$(CFLAGS_COMMON)) -DSPARKY_SINGLE $(FW_INC)
$(FWT_BUILD)/arm/.ok: $(FW_CORE_SRC) $(FW_PROTO_SRC) $(FW_HDR)
	@mkdir -p $(@D)
	@for f in $(FW_CORE_SRC) $(FW_PROTO_SRC); do \
	  $(FWT_ARM_CC) $(FWT_ARM_FLAGS) -c $$f -o $(@D)/$$(basename $$f .c).o || exit 1; done
	@touch $@

.PHONY: check-firmware firmware-tests
firmware-tests: $(FWT_BUILD)/test_firmware $(FWT_BUILD)/test_firmware_f32
ALL_TARGETS += firmware-tests

check-firmware: $(FWT_BUILD)/test_firmware $(FWT_BUILD)/test_firmware_f32 $(BIN)/sparky-dyn $(FW_VENV)/.cantools-ok \
                $(BIN)/sparky-fw
	@pass=0; fail=0; \
	echo "--- double build"; if $(FWT_BUILD)/test_firmware; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	echo "--- float build (SPARKY_SINGLE)"; if $(FWT_BUILD)/test_firmware_f32; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	echo "--- Cortex-M4F compile of firmware/core and firmware/proto"; \
	if ! command -v $(FWT_ARM_CC) >/dev/null; then echo "FAIL: $(FWT_ARM_CC) not installed"; fail=$$((fail+1)); \
	elif $(MAKE) --no-print-directory $(FWT_BUILD)/arm/.ok; then echo "ok: compiles with -mcpu=cortex-m4 -mfloat-abi=hard"; pass=$$((pass+1)); \
	else fail=$$((fail+1)); fi; \
	echo "--- sparky-fw command line and error paths"; \
	if tests/firmware/test_fw_cli.sh $(BIN)/sparky-fw; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	echo "--- host tools (sparky-dyn can) without a bus"; \
	if tests/firmware/test_can_cli.sh $(BIN)/sparky-dyn $(FW_PY) data/sparky.dbc; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	echo "$$pass passed, $$fail failed"; test $$fail -eq 0
CHECK_TARGETS += check-firmware
DEB_PACKAGES += check gcc-arm-none-eabi libnewlib-arm-none-eabi
