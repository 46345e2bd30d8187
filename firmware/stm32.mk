# firmware/stm32.mk - the STM32F405 (Cortex-M4F, 168 MHz, bxCAN) images.
# The port is firmware/port/stm32f405/, the self-test image tests/stm32/selftest/,
# the measuring tools tools/mcu/.
#
#   make firmware         flash image build/firmware/sparky-stm32f405.{elf,bin,hex,map}
#   make firmware-test    self-test image on qemu-system-arm -M netduinoplus2 (semihosting):
#                         start-up, the library's reference vectors and the core's tick
#                         against the host's single-precision build; needs exit status 0
#                         AND a "selftest: PASS" line
#   make firmware-report  flash/RAM use, library code size, worst stack per function,
#                         branch check of the hot path from the disassembly, instruction
#                         counts per call under qemu -icount, against the budgets
#   make check-mcu-fixed-cost  (in make check) fails when a HOT function of sparky.h or full.h
#                         or anything it calls has a conditional/indirect/backward
#                         branch in its Cortex-M4F disassembly, or executes a
#                         different instruction count for any input under qemu -icount
#                         (every trig quadrant, NaN/inf, singular, invalid params, bad
#                         enums), or when docs/mcu-costs.md is not the measured
#                         instructions and stack per call; a few seconds.
#                         firmware-report exits 1 on the same.
#   make mcu-costs        rewrites docs/mcu-costs.md from those measurements (after a
#                         library change moves a figure; say why in the commit)
#   make firmware-opt-compare  library flash vs instruction counts for the library
#                         objects at -O2 (the default), -Os and mixed (ARM_LIB_OPT below)
#   make flash            write the flash image with st-flash (FLASH_TOOL=openocd for
#                         OpenOCD); needs an ST-LINK and the board (not tried here)
#
# Build variables: FW_NODE_ID (1), FW_TICK_HZ (1000; 100..10000 dividing 1 MHz, and
# at most the highest rate of the tick budget in docs/mcu-costs.md), FW_TICK_TIMER
# (7: the tick's timer, board configuration, below).
# The toolchain is Debian's gcc-arm-none-eabi + libnewlib-arm-none-eabi; without
# it `make` skips the images (and says so) and these targets fail with a message.

DEB_PACKAGES += gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm

ARM_CC := arm-none-eabi-gcc
ARM_SIZE := arm-none-eabi-size
ARM_OBJCOPY := arm-none-eabi-objcopy
ARM_OBJDUMP := arm-none-eabi-objdump
QEMU_ARM := qemu-system-arm
HAVE_ARM_CC := $(shell command -v $(ARM_CC) 2>/dev/null)

FW_NODE_ID ?= 1
FW_TICK_HZ ?= 1000
# The tick's timer, board configuration: 2, 3, 4, 5 or 7 (TIMn on APB1).
# TIM7 is free on ODrive v3.6 (which uses TIM1-5, 8, 13, 14); qemu models
# TIM2-5 only, so the images run under qemu (the self-test and a copy of
# the flash image) tick on TIM2 (QEMU_TICK_TIMER).
FW_TICK_TIMER ?= 7
QEMU_TICK_TIMER := 2
# The tick budget: the highest FW_TICK_HZ at which every tick class's upper
# cycle estimate is at most 25 % of the period, as make mcu-costs measured
# and wrote it into docs/mcu-costs.md (check-mcu-fixed-cost keeps it true).
FW_TICK_HZ_MAX := $(shell sed -n 's/^Highest tick rate at which every class fits: \([0-9]*\) Hz .*/\1/p' docs/mcu-costs.md)
# Stack limits that fail the build (bytes per function, -Werror=stack-usage):
# the library's budget (256 B), the port and the core, the self-test code
# (semihosting printf buffers).
FW_LIB_STACK_MAX ?= 256
FW_PORT_STACK_MAX ?= 512
FW_TEST_STACK_MAX ?= 1024

STM_DIR := firmware/port/stm32f405
# The tools that measure the images (tools/mcu/) and the self-test image's
# sources (tests/stm32/selftest/), apart from the port.
MCU_TOOLS := tools/mcu
STM_TEST_DIR := tests/stm32/selftest
FWB := $(BUILD)/firmware
ARM_OBJ := $(OBJ)/arm

ARM_ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
ARM_CFLAGS := -std=c11 $(WARN) $(ARM_ARCH) -DSPARKY_SINGLE -fno-math-errno -ffp-contract=off \
              -O2 -g -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su
ARM_LDFLAGS := $(ARM_ARCH) -nostartfiles -T $(STM_DIR)/stm32f405.ld -Wl,--gc-sections

# --- the library, compiled for the MCU -----------------------------------------
# ARM_LIB_OPT: the library objects' optimisation, after ARM_CFLAGS' -O2 (the
# last -O wins); ARM_LIB_OPT_<file> (e.g. ARM_LIB_OPT_model) overrides it for
# one source.  Use a separate BUILD= tree per setting (objects do not depend
# on these variables).  firmware-report prints what was used.
# The default is -O2: make firmware-opt-compare measures -O2, -Os and -Os
# with dynamics.c and model.c at -O2; -O2 gives the fewest instructions per
# tick and per sparky_model_forward (the control budgets), -Os less flash,
# still above the 4 KiB goal (make firmware-opt-compare prints the figures).
ARM_LIB_OPT ?= -O2
# ARM_LIB_LOOPS_<file>: added after the optimisation.  The full model's
# solve is written as loops of fixed trip count (5 rows, 5 coordinates);
# gcc -O2 keeps them as loops and turns the zeroing of its rows into a
# memset call, both branches that the branch check of check-mcu-fixed-cost
# rejects.  These flags unroll them completely (small helpers inlined into
# the loops so that their row index is a constant) and keep the zeroing
# inline: straight-line code, each function's frame within FW_LIB_STACK_MAX.
ARM_LIB_LOOPS_full ?= -fpeel-loops -fno-tree-loop-distribute-patterns \
  --param max-completely-peeled-insns=8000 --param max-completely-peel-times=64 \
  --param max-inline-insns-auto=60
ARM_LIB_OBJ := $(patsubst lib/src/%.c,$(ARM_OBJ)/lib/%.o,$(LIB_SRC))
$(ARM_OBJ)/lib/%.o: lib/src/%.c $(LIB_HDR)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) $(or $(ARM_LIB_OPT_$*),$(ARM_LIB_OPT)) $(ARM_LIB_LOOPS_$*) \
	  -Werror=stack-usage=$(FW_LIB_STACK_MAX) -Ilib/include -c $< -o $@

# --- the core and the generated packing code (firmware/core, firmware/proto) ---
STM_CORE_SRC := $(wildcard firmware/core/*.c) $(wildcard firmware/proto/*.c)
STM_CORE_HDR := $(wildcard firmware/core/*.h firmware/proto/*.h firmware/params/*.h)
STM_CORE_INC := -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params
ARM_CORE_OBJ := $(patsubst firmware/%.c,$(ARM_OBJ)/fw/%.o,$(STM_CORE_SRC))
$(ARM_OBJ)/fw/%.o: firmware/%.c $(STM_CORE_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Werror=stack-usage=$(FW_PORT_STACK_MAX) $(STM_CORE_INC) -c $< -o $@

# --- the port ---------------------------------------------------------------------
STM_HDR := $(wildcard $(STM_DIR)/*.h)
STM_PORT_SRC := bxcan.c clock.c tick.c cycles.c motor.c vectors.c system.c hal.c flash.c
STM_PORT_SRC += iwdg.c sensors.c
ARM_PORT_OBJ := $(patsubst %.c,$(ARM_OBJ)/port/%.o,$(STM_PORT_SRC)) $(ARM_OBJ)/port/startup.o
ARM_MAIN_OBJ := $(ARM_OBJ)/port/main.o
# The port is compiled with the node id, the tick rate and the build id:
# checked here (the image would otherwise build and then reset at every boot
# on a rate its timer cannot make) and kept in a stamp (fw_stamp, firmware.mk).
FW_STM_STAMP := $(ARM_OBJ)/port/config.stamp
$(FW_STM_STAMP): FORCE
	@case '$(FW_NODE_ID)' in ''|*[!0-9]*) bad=1;; *) bad=$$(( $(FW_NODE_ID) < 1 || $(FW_NODE_ID) > 63 ));; esac; \
	if [ "$$bad" != 0 ]; then echo "firmware: FW_NODE_ID=$(FW_NODE_ID): expected 1..63" >&2; exit 1; fi
	@case '$(FW_TICK_HZ)' in ''|*[!0-9]*) bad=1;; \
	  *) bad=$$(( $(FW_TICK_HZ) < 100 || $(FW_TICK_HZ) > 10000 || 1000000 % $(FW_TICK_HZ) != 0 ));; esac; \
	if [ "$$bad" != 0 ]; then echo "firmware: FW_TICK_HZ=$(FW_TICK_HZ): expected 100..10000 Hz dividing 1 MHz" >&2; exit 1; fi
	@case '$(FW_TICK_HZ_MAX)' in ''|*[!0-9]*) \
	  echo "firmware: FW_TICK_HZ=$(FW_TICK_HZ): docs/mcu-costs.md gives no highest tick rate (make mcu-costs writes it)" >&2; exit 1;; esac; \
	if [ $(FW_TICK_HZ) -gt $(FW_TICK_HZ_MAX) ]; then \
	  echo "firmware: FW_TICK_HZ=$(FW_TICK_HZ): above $(FW_TICK_HZ_MAX) Hz, the highest rate at which every tick class's upper cycle estimate fits in 25 % of the period (docs/mcu-costs.md)" >&2; exit 1; fi
	@case '$(FW_TICK_TIMER)' in 2|3|4|5|7) ;; \
	  *) echo "firmware: FW_TICK_TIMER=$(FW_TICK_TIMER): expected 2, 3, 4, 5 or 7 (TIMn on APB1; 7 is free on ODrive v3.6)" >&2; exit 1;; esac
	$(call fw_stamp,$@,FW_NODE_ID=$(FW_NODE_ID) FW_TICK_HZ=$(FW_TICK_HZ) FW_TICK_TIMER=$(FW_TICK_TIMER) FW_BUILD_ID=$(or $(FW_BUILD_ID),0))
$(ARM_OBJ)/port/%.o: $(STM_DIR)/%.c $(STM_HDR) $(STM_CORE_HDR) $(LIB_HDR) $(FW_STM_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Werror=stack-usage=$(FW_PORT_STACK_MAX) $(STM_CORE_INC) \
	  -DFW_NODE_ID=$(FW_NODE_ID) -DFW_TICK_HZ=$(FW_TICK_HZ) -DFW_BUILD_ID=$(or $(FW_BUILD_ID),0) \
	  -DFW_TICK_TIMER=$(FW_TICK_TIMER) -c $< -o $@
# The tick on the timer qemu models, for the images run there.
ARM_QEMU_TICK_OBJ := $(ARM_OBJ)/port-qemu/tick.o
ARM_PORT_QEMU_OBJ := $(filter-out $(ARM_OBJ)/port/tick.o,$(ARM_PORT_OBJ)) $(ARM_QEMU_TICK_OBJ)
$(ARM_QEMU_TICK_OBJ): $(STM_DIR)/tick.c $(STM_HDR) $(FW_STM_STAMP)
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_CFLAGS) -Werror=stack-usage=$(FW_PORT_STACK_MAX) $(STM_CORE_INC) \
	  -DFW_TICK_TIMER=$(QEMU_TICK_TIMER) -c $< -o $@
$(ARM_OBJ)/port/startup.o: $(STM_DIR)/startup.S
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_ARCH) -c $< -o $@

# --- the flash image ----------------------------------------------------------------
# newlib-nano with nosys stubs: the image uses no stdio and never exits.
FW_ELF := $(FWB)/sparky-stm32f405.elf
$(FW_ELF): $(ARM_MAIN_OBJ) $(ARM_PORT_OBJ) $(ARM_CORE_OBJ) $(ARM_LIB_OBJ) $(STM_DIR)/stm32f405.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDFLAGS) --specs=nano.specs --specs=nosys.specs -Wl,-Map=$(FWB)/sparky-stm32f405.map \
	  -o $@ $(ARM_MAIN_OBJ) $(ARM_PORT_OBJ) $(ARM_CORE_OBJ) $(ARM_LIB_OBJ) -lm
# The same image ticking on QEMU_TICK_TIMER, for the smoke run under qemu.
FW_QEMU_ELF := $(FWB)/sparky-stm32f405-qemu.elf
$(FW_QEMU_ELF): $(ARM_MAIN_OBJ) $(ARM_PORT_QEMU_OBJ) $(ARM_CORE_OBJ) $(ARM_LIB_OBJ) $(STM_DIR)/stm32f405.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDFLAGS) --specs=nano.specs --specs=nosys.specs \
	  -o $@ $(ARM_MAIN_OBJ) $(ARM_PORT_QEMU_OBJ) $(ARM_CORE_OBJ) $(ARM_LIB_OBJ) -lm
$(FWB)/%.bin: $(FWB)/%.elf
	$(ARM_OBJCOPY) -O binary $< $@
$(FWB)/%.hex: $(FWB)/%.elf
	$(ARM_OBJCOPY) -O ihex $< $@

.PHONY: firmware firmware-test firmware-report firmware-opt-compare check-mcu-fixed-cost flash firmware-need-arm firmware-need-qemu
firmware-need-arm:
	@if [ -z "$(HAVE_ARM_CC)" ]; then \
	  echo "firmware: $(ARM_CC) not found: install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm (make deps)"; \
	  exit 1; fi
firmware-need-qemu:
	@command -v $(QEMU_ARM) >/dev/null || { \
	  echo "firmware: $(QEMU_ARM) not found: install qemu-system-arm (make deps)"; exit 1; }
firmware: firmware-need-arm $(FW_ELF) $(FWB)/sparky-stm32f405.bin $(FWB)/sparky-stm32f405.hex
	@$(ARM_SIZE) $(FW_ELF)

# In make check whether or not the compiler is there: without it these
# suites fail and say what to install, rather than drop out of the count.
CHECK_TARGETS += firmware-test check-mcu-fixed-cost
ifneq ($(HAVE_ARM_CC),)
ALL_TARGETS += firmware
else
ALL_TARGETS += firmware-skipped
.PHONY: firmware-skipped
firmware-skipped:
	@echo "firmware: skipped ($(ARM_CC) not installed; make deps installs it)"
endif

# --- the self-test image --------------------------------------------------------------
STM_GEN := $(FWB)/gen
STM_HOST_OBJ := $(OBJ)/stm32host
STM_TEST_HDR := $(wildcard $(STM_TEST_DIR)/*.h)
# Shared by the host generator and the MCU self-test.
STM_SHARED_SRC := refvec.c corevec.c
STM_TEST_SRC := selftest.c icount.c semihost.c selftest_core.c $(STM_SHARED_SRC)
ARM_TEST_OBJ := $(patsubst %.c,$(ARM_OBJ)/selftest/%.o,$(STM_TEST_SRC)) $(ARM_OBJ)/selftest/expected.o
STM_TEST_CFLAGS = $(ARM_CFLAGS) -Werror=stack-usage=$(FW_TEST_STACK_MAX) $(STM_CORE_INC) \
                  -I$(STM_TEST_DIR) -I$(STM_DIR)
$(ARM_OBJ)/selftest/%.o: $(STM_TEST_DIR)/%.c $(STM_TEST_HDR) $(STM_HDR) $(STM_CORE_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(ARM_CC) $(STM_TEST_CFLAGS) -c $< -o $@
$(ARM_OBJ)/selftest/expected.o: $(STM_GEN)/expected.c $(STM_TEST_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(ARM_CC) $(STM_TEST_CFLAGS) -c $< -o $@

# The host generator: the same vector code against the host's libsparky_f32
# (and the core built for the host in single precision).
STM_HOST_SRC := gen_expected.c $(STM_SHARED_SRC)
STM_HOST_OBJS := $(patsubst %.c,$(STM_HOST_OBJ)/%.o,$(STM_HOST_SRC)) \
                 $(patsubst firmware/%.c,$(STM_HOST_OBJ)/fw/%.o,$(STM_CORE_SRC))
$(STM_HOST_OBJ)/%.o: $(STM_TEST_DIR)/%.c $(STM_TEST_HDR) $(STM_CORE_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_COMMON) -DSPARKY_SINGLE $(STM_CORE_INC) -I$(STM_TEST_DIR) -c $< -o $@
$(STM_HOST_OBJ)/fw/%.o: firmware/%.c $(STM_CORE_HDR) $(LIB_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_COMMON) -DSPARKY_SINGLE $(STM_CORE_INC) -c $< -o $@
$(STM_HOST_OBJ)/gen_expected: $(STM_HOST_OBJS) $(SPARKY_F32_A)
	$(CC) $(LDFLAGS) -o $@ $(STM_HOST_OBJS) $(SPARKY_F32_A) -lm
$(STM_GEN)/expected.c: $(STM_HOST_OBJ)/gen_expected data/sparky.params
	@mkdir -p $(@D)
	$(STM_HOST_OBJ)/gen_expected data/sparky.params $@

FW_TEST_ELF := $(FWB)/sparky-stm32f405-selftest.elf
$(FW_TEST_ELF): $(ARM_TEST_OBJ) $(ARM_PORT_QEMU_OBJ) $(ARM_CORE_OBJ) \
                $(ARM_LIB_OBJ) $(STM_DIR)/stm32f405.ld
	@mkdir -p $(@D)
	$(ARM_CC) $(ARM_LDFLAGS) --specs=rdimon.specs -Wl,-Map=$(FWB)/sparky-stm32f405-selftest.map \
	  -o $@ $(ARM_TEST_OBJ) $(ARM_PORT_QEMU_OBJ) $(ARM_CORE_OBJ) \
	  $(ARM_LIB_OBJ) -lm

QEMU_STM := $(QEMU_ARM) -M netduinoplus2 -display none -serial none -monitor none \
            -semihosting-config enable=on,target=native
firmware-test: firmware-need-arm firmware-need-qemu $(FW_TEST_ELF) firmware $(FW_QEMU_ELF)
	@$(STM_TEST_DIR)/run-selftest.sh "$(QEMU_STM)" $(FW_TEST_ELF) $(FWB)/selftest.log $(FW_QEMU_ELF) \
	  $(FW_ELF) $(FW_TICK_TIMER)

# Each library source's optimisation ("dynamics.c:-O2 ..."): printed by the
# report; docs/mcu-costs.md is compared only when all are -O2.
ARM_LIB_OPT_USED = $(foreach f,$(LIB_SRC),$(notdir $(f)):$(or $(ARM_LIB_OPT_$(basename $(notdir $(f)))),$(ARM_LIB_OPT)))
# And the sources' extra loop flags ("full.c:-fpeel-loops ...").
ARM_LIB_LOOPS_USED = $(strip $(foreach f,$(LIB_SRC),$(if $(ARM_LIB_LOOPS_$(basename $(notdir $(f)))),$(notdir $(f)):$(strip $(ARM_LIB_LOOPS_$(basename $(notdir $(f))))))))
firmware-report: firmware-need-arm firmware-need-qemu $(FW_TEST_ELF) firmware
	@ARM_LIB_OPT_USED="$(ARM_LIB_OPT_USED)" ARM_LIB_LOOPS_USED="$(ARM_LIB_LOOPS_USED)" \
	  $(MCU_TOOLS)/report.sh "$(QEMU_STM)" $(FWB) $(ARM_OBJ) $(FW_LIB_STACK_MAX)

# Flash against instruction counts for -O2, -Os and mixed (three
# firmware-report runs in $(BUILD)-opt-*; a few minutes; not part of check).
firmware-opt-compare: firmware-need-arm firmware-need-qemu
	@$(MCU_TOOLS)/opt-compare.sh "$(MAKE)" $(BUILD)

check-mcu-fixed-cost: firmware-need-arm firmware-need-qemu $(FW_TEST_ELF) $(FW_ELF)
	@ARM_LIB_OPT_USED="$(ARM_LIB_OPT_USED)" \
	  $(MCU_TOOLS)/check-fixed-cost.sh "$(QEMU_STM)" $(FW_TEST_ELF) $(FWB)/sparky-stm32f405.map \
	    $(FWB)/fixed-cost $(ARM_OBJ)/lib

# The same measurements, written to docs/mcu-costs.md (which the check above
# compares); not in make all or check, as the file is committed.
.PHONY: mcu-costs
mcu-costs: firmware-need-arm firmware-need-qemu $(FW_TEST_ELF) $(FW_ELF)
	@ARM_LIB_OPT_USED="$(ARM_LIB_OPT_USED)" \
	  $(MCU_TOOLS)/check-fixed-cost.sh --write "$(QEMU_STM)" $(FW_TEST_ELF) $(FWB)/sparky-stm32f405.map \
	    $(FWB)/fixed-cost $(ARM_OBJ)/lib

# st-flash (Debian package stlink-tools) writes the raw binary at the start of
# flash; OpenOCD (package openocd) programs the ELF through an ST-LINK.
FLASH_TOOL ?= st-flash
flash: firmware
	@case "$(FLASH_TOOL)" in \
	  st-flash) command -v st-flash >/dev/null || { echo "flash: st-flash not found (apt-get install stlink-tools)"; exit 1; }; \
	    st-flash --reset write $(FWB)/sparky-stm32f405.bin 0x08000000 ;; \
	  openocd) command -v openocd >/dev/null || { echo "flash: openocd not found (apt-get install openocd)"; exit 1; }; \
	    openocd -f interface/stlink.cfg -f target/stm32f4x.cfg \
	      -c "program $(FW_ELF) verify reset exit" ;; \
	  *) echo "flash: FLASH_TOOL must be st-flash or openocd"; exit 1 ;; \
	esac
