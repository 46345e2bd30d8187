# tests/stm32/stm32.mk - host unit tests of the STM32F405 bxCAN driver
# (firmware/port/stm32f405/bxcan.c) against a model of its registers
# (tests/stm32/bxcan_model.c), of the independent watchdog (iwdg.c,
# iwdg_model.c) and of the tick's time base (tick_time.h, tim_model.c),
# with Check.
#
#   make stm32-test     (in CHECK_TARGETS)

STM32T_OBJ := $(OBJ)/stm32test
STM32T_BIN := $(STM32T_OBJ)/test_bxcan
# The independent watchdog against a model of its registers.
STM32T_IWDG_BIN := $(STM32T_OBJ)/test_iwdg
STM32T_IWDG_OBJS := $(STM32T_OBJ)/iwdg.o $(STM32T_OBJ)/iwdg_model.o $(STM32T_OBJ)/test_iwdg.o
# The tick's time base against a model of the timer's registers.
STM32T_TICK_BIN := $(STM32T_OBJ)/test_tick_time
STM32T_TICK_OBJS := $(STM32T_OBJ)/tim_model.o $(STM32T_OBJ)/test_tick_time.o
STM32T_CFLAGS = $(CFLAGS_COMMON) -Ifirmware/port/stm32f405 -Itests/stm32 $(shell pkg-config --cflags check)
STM32T_LIBS = $(shell pkg-config --libs check)
STM32T_OBJS := $(STM32T_OBJ)/bxcan.o $(STM32T_OBJ)/bxcan_model.o $(STM32T_OBJ)/test_bxcan.o

$(STM32T_OBJ)/bxcan.o $(STM32T_OBJ)/iwdg.o: $(STM32T_OBJ)/%.o: firmware/port/stm32f405/%.c
	@mkdir -p $(@D)
	$(CC) $(STM32T_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(STM32T_OBJ)/%.o: tests/stm32/%.c
	@mkdir -p $(@D)
	$(CC) $(STM32T_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(STM32T_BIN): $(STM32T_OBJS)
	$(CC) $(LDFLAGS) -o $@ $^ $(STM32T_LIBS)
$(STM32T_IWDG_BIN): $(STM32T_IWDG_OBJS)
	$(CC) $(LDFLAGS) -o $@ $^ $(STM32T_LIBS)
$(STM32T_TICK_BIN): $(STM32T_TICK_OBJS)
	$(CC) $(LDFLAGS) -o $@ $^ $(STM32T_LIBS)

.PHONY: stm32-test
stm32-test: $(STM32T_BIN) $(STM32T_IWDG_BIN) $(STM32T_TICK_BIN)
	$(STM32T_BIN)
	$(STM32T_IWDG_BIN)
	$(STM32T_TICK_BIN)
CHECK_TARGETS += stm32-test

# The flash image follows FW_NODE_ID and FW_TICK_HZ and refuses values the
# port cannot run (tests/stm32/build_vars.sh; rebuilds the port objects of
# $(BUILD) twice and leaves the default image).
.PHONY: check-fw-build-vars
check-fw-build-vars: firmware-need-arm
	@sh tests/stm32/build_vars.sh "$(MAKE)" "$(BUILD)"
CHECK_TARGETS += check-fw-build-vars

# The flash driver (firmware/port/stm32f405/flash.c) against a model of the
# flash interface's registers (tests/stm32/flash_model.c), and the parameter
# store (firmware/core/fw_store.c) over it: part of stm32-test.
STM32T_FLASH_BIN := $(STM32T_OBJ)/test_flash
STM32T_FLASH_CFLAGS = $(STM32T_CFLAGS) $(FW_INC)
STM32T_FLASH_OBJS := $(STM32T_OBJ)/flash.o $(STM32T_OBJ)/flash_model.o $(STM32T_OBJ)/test_flash.o
$(STM32T_OBJ)/flash.o: firmware/port/stm32f405/flash.c
	@mkdir -p $(@D)
	$(CC) $(STM32T_FLASH_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(STM32T_OBJ)/flash_model.o $(STM32T_OBJ)/test_flash.o: $(STM32T_OBJ)/%.o: tests/stm32/%.c
	@mkdir -p $(@D)
	$(CC) $(STM32T_FLASH_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(STM32T_FLASH_BIN): $(STM32T_FLASH_OBJS) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A)
	$(CC) $(LDFLAGS) -o $@ $^ $(STM32T_LIBS) -lm
stm32-test: stm32-test-flash
.PHONY: stm32-test-flash
stm32-test-flash: $(STM32T_FLASH_BIN)
	$(STM32T_FLASH_BIN)
