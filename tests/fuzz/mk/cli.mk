# Fuzz targets of the CLI's parsers (tests/fuzz/fuzz_cli.c): cli_params
# (parameter file, --set, numbers, --vary) and cli_profile (profile CSV).
# Included by tests/fuzz/fuzz.mk.
FUZZ_CLI_SRC := cli/paramfile.c cli/parse.c cli/profile.c cli/textfile.c
FUZZ_NAMES += cli_params cli_profile
FUZZ_MAXLEN_cli_params := 4096
FUZZ_MAXLEN_cli_profile := 8192
FUZZ_CLI_INC := -D_GNU_SOURCE -Icli $(shell pkg-config --cflags inih 2>/dev/null)
FUZZ_CLI_LIBS := $(or $(shell pkg-config --libs inih 2>/dev/null),-linih)
FUZZ_CLI_OBJ := $(patsubst cli/%.c,$(FUZZ_OBJ)/cli/%.o,$(FUZZ_CLI_SRC)) $(FUZZ_OBJ)/cli/fmt_shortest.o
# Messages print numbers with fmt_num (cli/fmt_shortest.cc: std::to_chars),
# so the targets link that one C++ file and libstdc++.
FUZZ_CXX ?= clang++
FUZZ_CLI_CXXFLAGS := $(filter-out -std=c11,$(FUZZ_CFLAGS_LIB)) -std=c++17 -fno-exceptions -fno-rtti -Icli
FUZZ_CLI_LIBS += -lstdc++
$(FUZZ_OBJ)/cli/fmt_shortest.o: cli/fmt_shortest.cc
	@mkdir -p $(@D)
	$(FUZZ_CXX) $(FUZZ_CLI_CXXFLAGS) $(DEPFLAGS) -c $< -o $@

$(FUZZ_OBJ)/cli/%.o: cli/%.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS_LIB) $(FUZZ_CLI_INC) $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fuzz_cli_params.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_CLI_PARAMS $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/fuzz_cli_profile.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_CLI_PROFILE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/fuzz_cli_params: $(FUZZ_OBJ)/fuzz_cli_params.o $(FUZZ_CLI_OBJ) $(FUZZ_LIB_OBJ_D)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm
$(FUZZ_DIR)/fuzz_cli_profile: $(FUZZ_OBJ)/fuzz_cli_profile.o $(FUZZ_CLI_OBJ) $(FUZZ_LIB_OBJ_D)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm

# Regression drivers against the CLI's own objects (built by cli/cli.mk).
FUZZ_CLI_REAL_OBJ := $(patsubst cli/%.c,$(OBJ)/cli/%.o,$(FUZZ_CLI_SRC)) $(OBJ)/cli/fmt_shortest.o
$(FUZZ_OBJ)/reg/fuzz_cli_params.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_CLI_PARAMS $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/reg/fuzz_cli_profile.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(CC) $(FUZZ_REG_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_CLI_PROFILE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/regress_cli_params: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_cli_params.o $(FUZZ_CLI_REAL_OBJ) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm
$(FUZZ_DIR)/regress_cli_profile: $(FUZZ_OBJ)/reg/fuzz_main.o $(FUZZ_OBJ)/reg/fuzz_cli_profile.o $(FUZZ_CLI_REAL_OBJ) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm

# Strict builds (see fuzz-known in tests/fuzz/fuzz.mk).
FUZZ_STRICT_NAMES += cli_params cli_profile
$(FUZZ_OBJ)/strict/fuzz_cli_params.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_STRICT -DFUZZ_CLI_PARAMS $(DEPFLAGS) -c $< -o $@
$(FUZZ_OBJ)/strict/fuzz_cli_profile.o: tests/fuzz/fuzz_cli.c
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_CLI_INC) -DFUZZ_STRICT -DFUZZ_CLI_PROFILE $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/fuzz_strict_cli_params: $(FUZZ_OBJ)/strict/fuzz_cli_params.o $(FUZZ_CLI_OBJ) $(FUZZ_LIB_OBJ_D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm
$(FUZZ_DIR)/fuzz_strict_cli_profile: $(FUZZ_OBJ)/strict/fuzz_cli_profile.o $(FUZZ_CLI_OBJ) $(FUZZ_LIB_OBJ_D)
	$(FUZZ_CC) $(FUZZ_LDFLAGS) -o $@ $^ $(FUZZ_CLI_LIBS) -lm
