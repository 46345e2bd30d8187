# tests/vcan/: integration tests on a real SocketCAN vcan bus (the host's own
# kernel when it has vcan, else a small qemu VM).  `make check-vcan`.
#
# The harness's own clients are built into $(BUILD)/vcan/bin; run.sh copies
# them (with their shared libraries) into the VM.  check-vcan also builds and
# tests the firmware's Linux port (sparky-fw) and the host tools (sparky-dyn can).
VCAN_BIN := $(BUILD)/vcan/bin
VCAN_OBJ := $(OBJ)/vcan
VCAN_CFLAGS := $(CFLAGS_COMMON)

VCAN_TOOL := $(VCAN_BIN)/vcan-tool
VCAN_FC := $(VCAN_BIN)/fw-client
VCAN_PLANT_HOST := $(VCAN_BIN)/plant-host
VCAN_PROGS := $(VCAN_TOOL) $(VCAN_FC) $(VCAN_PLANT_HOST)

# fw-client: the firmware test client, on the packing code generated from the
# DBC (firmware/proto/) and the parameter table (firmware/core/fw_params.c),
# compiled here into our own objects.
VCAN_FC_INC := -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params -Itests/vcan
$(VCAN_OBJ)/fw_client.o: tests/vcan/fw_client.c
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(VCAN_FC_INC) $(DEPFLAGS) -c $< -o $@
$(VCAN_OBJ)/fw/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(VCAN_FC_INC) $(DEPFLAGS) -c $< -o $@
$(VCAN_FC): $(VCAN_OBJ)/fw_client.o $(VCAN_OBJ)/vcan_common.o $(VCAN_OBJ)/fw/proto/sparky_can.o \
            $(VCAN_OBJ)/fw/core/fw_params.o $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm

# plant-host: the closed-loop tests' host (velocity Commands), on the same
# generated packing code.
$(VCAN_OBJ)/plant_host.o: tests/vcan/plant_host.c
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(VCAN_FC_INC) $(DEPFLAGS) -c $< -o $@
$(VCAN_PLANT_HOST): $(VCAN_OBJ)/plant_host.o $(VCAN_OBJ)/vcan_common.o $(VCAN_OBJ)/fw/proto/sparky_can.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm

$(VCAN_OBJ)/%.o: tests/vcan/%.c
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(DEPFLAGS) -c $< -o $@

$(VCAN_TOOL): $(VCAN_OBJ)/vcan_tool.o $(VCAN_OBJ)/vcan_common.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^

# cantools for decoding candump captures: the build's venv (firmware/firmware.mk's
# FW_VENV, with the versions the firmware's generator pins).
VCAN_PY := $(FW_PY)

# The firmware port (firmware/firmware.mk), the CLI (cli/cli.mk) and the DBC.
VCAN_DBC := data/sparky.dbc
VCAN_FW := $(BIN)/sparky-fw
VCAN_DYN := $(BIN)/sparky-dyn
VCAN_DEPS := $(VCAN_PROGS) $(VCAN_FW) $(VCAN_DYN) $(FW_VENV)/.cantools-ok

.PHONY: vcan-tools check-vcan
vcan-tools: $(VCAN_PROGS)
ALL_TARGETS += vcan-tools

# The Python client's test runs sparky.can from the package's venv
# (python/python.mk: make python), copied into the VM.
check-vcan: $(VCAN_DEPS) python
	@BUILD=$(BUILD) TOOLS=$(VCAN_BIN) SPARKY_FW=$(VCAN_FW) SPARKY_DYN=$(VCAN_DYN) \
	  DBC=$(VCAN_DBC) VENV_PY=$(VCAN_PY) SPARKY_PY=$(abspath $(PY_PY)) tests/vcan/run.sh
CHECK_TARGETS += check-vcan

DEB_PACKAGES += qemu-system-x86 busybox-static cpio can-utils xz-utils python3-venv

# sil-bench: the timings of make bench-sil (bench/sil_bench.sh), on the same
# generated packing code.  Built with the harness's clients, so that the VM
# carries it; its option handling is checked by check-sil-bench-opts.
VCAN_SIL_BENCH := $(VCAN_BIN)/sil-bench
$(VCAN_OBJ)/sil_bench.o: tests/vcan/sil_bench.c
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) -D_GNU_SOURCE $(VCAN_FC_INC) $(DEPFLAGS) -c $< -o $@
$(VCAN_SIL_BENCH): $(VCAN_OBJ)/sil_bench.o $(VCAN_OBJ)/vcan_common.o $(VCAN_OBJ)/fw/proto/sparky_can.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm
vcan-tools: $(VCAN_SIL_BENCH)

.PHONY: check-sil-bench-opts
check-sil-bench-opts: $(VCAN_SIL_BENCH)
	@tests/vcan/sil_bench_opts.sh $(VCAN_SIL_BENCH)
CHECK_TARGETS += check-sil-bench-opts
