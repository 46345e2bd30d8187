# Fuzz target of the firmware core (tests/fuzz/fuzz_fw.c), double and float.
# Included by tests/fuzz/fuzz.mk.
FUZZ_NAMES += fw fw_f32
FUZZ_MAXLEN_fw := 4096
FUZZ_MAXLEN_fw_f32 := 4096
FUZZ_FW_INC := -Ifirmware/core -Ifirmware/proto -Ifirmware/params
FUZZ_FW_SRC := $(wildcard firmware/core/*.c) firmware/proto/sparky_can.c
FUZZ_FW_OBJ_D := $(patsubst firmware/%.c,$(FUZZ_OBJ)/fw/d/%.o,$(FUZZ_FW_SRC))
FUZZ_FW_OBJ_F := $(patsubst firmware/%.c,$(FUZZ_OBJ)/fw/f/%.o,$(FUZZ_FW_SRC))

# The cantools-generated packing code passes floats to double parameters,
# which clang's -Wdouble-promotion flags (gcc's does not): reported, and
# silenced here for that generated file only.
$(FUZZ_OBJ)/fw/d/proto/sparky_can.o $(FUZZ_OBJ)/fw/f/proto/sparky_can.o: FUZZ_FW_EXTRA := -Wno-double-promotion
$(FUZZ_OBJ)/fw/d/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_LIB) $(FUZZ_FW_INC) $(FUZZ_FW_EXTRA) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fw/f/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_LIB) $(FUZZ_FW_INC) $(FUZZ_FW_EXTRA) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fuzz_fw.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_FW_INC) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fuzz_fw_f32.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_FW_INC) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/fuzz_fw: $(FUZZ_OBJ)/fuzz_fw.o $(FUZZ_FW_OBJ_D) $(FUZZ_LIB_OBJ_D)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_fw_f32: $(FUZZ_OBJ)/fuzz_fw_f32.o $(FUZZ_FW_OBJ_F) $(FUZZ_LIB_OBJ_F)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm

# Regression drivers against the real firmware-core libraries.
$(FUZZ_OBJ)/reg/fuzz_fw.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(FUZZ_FW_INC) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/reg/fuzz_fw_f32.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(FUZZ_FW_INC) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/regress_fw: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_fw.o $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/regress_fw_f32: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_fw_f32.o $(FW_CORE_F32_A) $(FW_PROTO_A) $(SPARKY_F32_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm

# Strict builds (see fuzz-known in tests/fuzz/fuzz.mk).
FUZZ_STRICT_NAMES += fw fw_f32
$(FUZZ_OBJ)/strict/fuzz_fw.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_FW_INC) -DFUZZ_STRICT $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/strict/fuzz_fw_f32.o: tests/fuzz/fuzz_fw.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_FW_INC) -DFUZZ_STRICT -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/fuzz_strict_fw: $(FUZZ_OBJ)/strict/fuzz_fw.o $(FUZZ_FW_OBJ_D) $(FUZZ_LIB_OBJ_D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm
$(FUZZ_DIR)/fuzz_strict_fw_f32: $(FUZZ_OBJ)/strict/fuzz_fw_f32.o $(FUZZ_FW_OBJ_F) $(FUZZ_LIB_OBJ_F)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ -lm
