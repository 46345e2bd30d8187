# tests/vcan/: integration tests on a real SocketCAN vcan bus (the host's own
# kernel when it has vcan, else a small qemu VM).  `make check-vcan`.
#
# The harness's own clients are built into $(BUILD)/vcan/bin; run.sh copies
# them (with their shared libraries) into the VM.  When the firmware's Linux
# port and the host tools are part of the tree, check-vcan builds and tests
# them too; when they are not, their tests are not part of this build.
VCAN_BIN := $(BUILD)/vcan/bin
VCAN_OBJ := $(OBJ)/vcan
VCAN_CFLAGS := $(CFLAGS_COMMON)

VCAN_TOOL := $(VCAN_BIN)/vcan-tool
VCAN_PROGS := $(VCAN_TOOL)

# fw-client: the firmware test client, on the packing code generated from the
# DBC (firmware/proto/) and the parameter table (firmware/core/fw_params.c),
# compiled here into our own objects.
VCAN_FW_SRC := $(wildcard firmware/proto/sparky_can.c firmware/core/fw_params.c)
ifeq ($(words $(VCAN_FW_SRC)),2)
VCAN_FC := $(VCAN_BIN)/fw-client
VCAN_PROGS += $(VCAN_FC)
VCAN_FC_INC := -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params -Itests/vcan
VCAN_FC_HDR := firmware/proto/sparky_can.h firmware/core/fw_params.h tests/vcan/vcan_common.h \
               $(wildcard lib/include/sparky/*.h)
$(VCAN_OBJ)/fw_client.o: tests/vcan/fw_client.c $(VCAN_FC_HDR)
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(VCAN_FC_INC) -c $< -o $@
$(VCAN_OBJ)/fw/%.o: firmware/%.c $(VCAN_FC_HDR)
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) $(VCAN_FC_INC) -c $< -o $@
$(VCAN_FC): $(VCAN_OBJ)/fw_client.o $(VCAN_OBJ)/vcan_common.o $(VCAN_OBJ)/fw/proto/sparky_can.o \
            $(VCAN_OBJ)/fw/core/fw_params.o $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^ -lm
endif

$(VCAN_OBJ)/%.o: tests/vcan/%.c tests/vcan/vcan_common.h
	@mkdir -p $(@D)
	$(CC) $(VCAN_CFLAGS) -c $< -o $@

$(VCAN_TOOL): $(VCAN_OBJ)/vcan_tool.o $(VCAN_OBJ)/vcan_common.o
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) -o $@ $^

# cantools (from PyPI) in a venv of our own, for decoding candump captures.
VCAN_VENV := $(BUILD)/vcan/venv
VCAN_PY := $(VCAN_VENV)/bin/python3
# The versions the firmware's generator pins, when that file exists.
VCAN_REQ := $(wildcard firmware/proto/requirements.txt)
$(VCAN_VENV)/.cantools-ok: $(VCAN_REQ)
	@rm -rf $(VCAN_VENV)
	python3 -m venv $(VCAN_VENV)
	$(VCAN_VENV)/bin/pip install --quiet --disable-pip-version-check $(if $(VCAN_REQ),-r $(VCAN_REQ),cantools)
	@touch $@

# The firmware port and the DBC, when they exist in this tree.
# (Their fragments are read before this one; a fragment that names the
# binary is taken to build it.)
VCAN_DBC := $(wildcard data/sparky.dbc)
VCAN_FW := $(if $(wildcard firmware/port/linux/main.c),$(if $(shell grep -l 'sparky-fw' firmware/*.mk 2>/dev/null),$(BIN)/sparky-fw,),)
VCAN_DYN := $(if $(wildcard cli/can/*.c),$(if $(shell grep -l 'sparky-dyn' cli/*.mk 2>/dev/null),$(BIN)/sparky-dyn,),)
VCAN_DEPS := $(VCAN_PROGS) $(VCAN_FW) $(VCAN_DYN) $(if $(VCAN_DBC),$(VCAN_VENV)/.cantools-ok,)

.PHONY: vcan-tools check-vcan
vcan-tools: $(VCAN_PROGS)
ALL_TARGETS += vcan-tools

check-vcan: $(VCAN_DEPS)
	@BUILD=$(BUILD) TOOLS=$(VCAN_BIN) SPARKY_FW=$(VCAN_FW) SPARKY_DYN=$(VCAN_DYN) \
	  DBC=$(VCAN_DBC) VENV_PY=$(if $(VCAN_DBC),$(VCAN_PY),) tests/vcan/run.sh
CHECK_TARGETS += check-vcan

DEB_PACKAGES += qemu-system-x86 busybox-static cpio can-utils xz-utils python3-venv
