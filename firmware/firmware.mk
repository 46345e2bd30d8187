# firmware/: the motor-controller core, its CAN packing code (generated from
# data/sparky.dbc with cantools), the compiled-in parameter defaults
# (generated from data/sparky.params) and the Linux port build/bin/sparky-fw.
#
#   make sparky-fw     the Linux port (SocketCAN)
#   make regen         regenerate firmware/proto/, firmware/params/, the
#                      frame printer cli/can/can_print_gen.[ch] and the
#                      message tables of docs/protocol.md
#   make check-proto   fails if the committed generated files differ from a
#                      fresh generation, if a DBC signal lacks a unit /
#                      comment (firmware/proto/check_dbc_doc.py), or if the
#                      DBC's VERSION is not FW_PROTOCOL_MAJOR.MINOR of
#                      firmware/core/fw_core.h, if the DBC's ParamId value
#                      tables are not firmware/params/gen_params.py's list or
#                      not the firmware's table (check_param_ids.py), or if
#                      cantools users' checks fail (test_dbc_tools.py)
#                      (in CHECK_TARGETS)
#
# The core is built twice: against libsparky (double) for the host and
# against libsparky_f32 (float, SPARKY_SINGLE) as the MCU uses it.  The
# packing code does not depend on the precision: it is built once, into
# libsparky_proto, which the firmware and sparky-dyn (cli/) both link.

FW_CORE_SRC := $(wildcard firmware/core/*.c)
FW_PROTO_SRC := firmware/proto/sparky_can.c
# The headers, for the Cortex-M4F compile check of tests/firmware (the
# objects' header dependencies are generated: DEPFLAGS, in the Makefile).
FW_HDR := $(wildcard firmware/core/*.h) firmware/proto/sparky_can.h \
          firmware/params/sparky_params_default.h $(wildcard lib/include/sparky/*.h)
FW_INC := -Ilib/include -Ifirmware/core -Ifirmware/proto -Ifirmware/params
FW_CFLAGS := $(CFLAGS_COMMON) $(FW_INC)

FW_OBJ_D := $(patsubst firmware/%.c,$(OBJ)/firmware/d/%.o,$(FW_CORE_SRC))
FW_OBJ_F := $(patsubst firmware/%.c,$(OBJ)/firmware/f/%.o,$(FW_CORE_SRC))
FW_PROTO_OBJ := $(patsubst firmware/%.c,$(OBJ)/firmware/%.o,$(FW_PROTO_SRC))
FW_CORE_A := $(LIBDIR)/libsparky_fw.a
FW_CORE_F32_A := $(LIBDIR)/libsparky_fw_f32.a
FW_PROTO_A := $(LIBDIR)/libsparky_proto.a

$(OBJ)/firmware/d/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(OBJ)/firmware/proto/%.o: firmware/proto/%.c
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(OBJ)/firmware/f/%.o: firmware/%.c
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(FW_CORE_A): $(FW_OBJ_D)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(FW_CORE_F32_A): $(FW_OBJ_F)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(FW_PROTO_A): $(FW_PROTO_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# $(call fw_stamp,FILE,TEXT): FILE holds the build variables some objects are
# compiled with; rewritten only when they changed (its recipe runs on every
# make: FORCE), so those objects are rebuilt exactly when a variable changed,
# e.g. `make firmware FW_TICK_HZ=500` after a default build, or a new commit
# (the build id).
fw_stamp = @mkdir -p $(dir $1); printf '%s\n' '$2' | cmp -s - $1 || printf '%s\n' '$2' > $1
.PHONY: FORCE
FORCE:

# --- the Linux port ----------------------------------------------------------
FW_LINUX_SRC := $(wildcard firmware/port/linux/*.c)
FW_LINUX_LIBSRC := $(filter-out firmware/port/linux/main.c,$(FW_LINUX_SRC))
FW_LINUX_OBJ := $(patsubst firmware/%.c,$(OBJ)/firmware/d/%.o,$(FW_LINUX_LIBSRC))
FW_LINUX_MAIN_OBJ := $(OBJ)/firmware/d/port/linux/main.o
FW_LINUX_A := $(LIBDIR)/libsparky_fw_linux.a
# 24 bits of the source revision for the Version frame (0 outside git).
FW_BUILD_ID := 0x$(or $(shell git rev-parse --short=6 HEAD 2>/dev/null),0)
# A static binary copies into a minimal VM as it is (libc and libm only);
# the sanitizers cannot link statically.
FW_STATIC := $(if $(filter 1,$(SANITIZE)),,-static)

$(OBJ)/firmware/d/port/linux/%.o: firmware/port/linux/%.c
	@mkdir -p $(@D)
	$(CC) $(FW_CFLAGS) -D_GNU_SOURCE -DFW_BUILD_ID=$(FW_BUILD_ID) $(DEPFLAGS) -c $< -o $@
FW_LINUX_STAMP := $(OBJ)/firmware/d/port/linux/build-id.stamp
$(FW_LINUX_STAMP): FORCE
	$(call fw_stamp,$@,FW_BUILD_ID=$(FW_BUILD_ID))
$(FW_LINUX_MAIN_OBJ): $(FW_LINUX_STAMP)

$(FW_LINUX_A): $(FW_LINUX_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

$(BIN)/sparky-fw: $(FW_LINUX_MAIN_OBJ) $(FW_LINUX_A) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(FW_STATIC) -o $@ $(FW_LINUX_MAIN_OBJ) $(FW_LINUX_A) $(FW_CORE_A) $(FW_PROTO_A) $(SPARKY_A) -lm

.PHONY: sparky-fw
sparky-fw: $(BIN)/sparky-fw
ALL_TARGETS += sparky-fw

.PHONY: install-sparky-fw
install-sparky-fw: $(BIN)/sparky-fw
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/sparky
	install -m 755 $(BIN)/sparky-fw $(DESTDIR)$(PREFIX)/bin/
	install -m 644 data/sparky.dbc $(DESTDIR)$(PREFIX)/share/sparky/
INSTALL_TARGETS += install-sparky-fw

ALL_TARGETS += firmware-core
.PHONY: firmware-core
firmware-core: $(FW_CORE_A) $(FW_CORE_F32_A) $(FW_PROTO_A)

# --- generated code ------------------------------------------------------------
# cantools pinned by firmware/proto/requirements.txt, in a venv of our own.
FW_VENV := $(BUILD)/venv
FW_PY := $(FW_VENV)/bin/python3
FW_REQ := firmware/proto/requirements.txt
$(FW_VENV)/.cantools-ok: $(FW_REQ)
	@rm -rf $(FW_VENV)
	python3 -m venv $(FW_VENV)
	$(FW_VENV)/bin/pip install --quiet --disable-pip-version-check -r $(FW_REQ)
	@touch $@

.PHONY: regen check-proto
regen: $(FW_VENV)/.cantools-ok
	python3 firmware/params/gen_params.py --dbc data/sparky.dbc
	firmware/proto/regen.sh $(FW_PY) data/sparky.dbc firmware/proto
	python3 firmware/params/gen_params.py data/sparky.params firmware/params/sparky_params_default.h
	$(FW_PY) cli/can/gen_print.py data/sparky.dbc cli/can
	$(FW_PY) firmware/proto/gen_doc_tables.py data/sparky.dbc docs/protocol.md

# Regenerate into a temporary folder and compare with the committed files.
check-proto: $(FW_VENV)/.cantools-ok
	@tmp=$$(mktemp -d); pass=0; fail=0; \
	firmware/proto/regen.sh $(FW_PY) data/sparky.dbc $$tmp/proto || fail=$$((fail+1)); \
	python3 firmware/params/gen_params.py data/sparky.params $$tmp/sparky_params_default.h || fail=$$((fail+1)); \
	$(FW_PY) cli/can/gen_print.py data/sparky.dbc $$tmp/print || fail=$$((fail+1)); \
	for f in can_print_gen.c can_print_gen.h; do \
	  if diff -u cli/can/$$f $$tmp/print/$$f; then echo "ok: cli/can/$$f matches data/sparky.dbc"; pass=$$((pass+1)); \
	  else echo "FAIL: cli/can/$$f differs from a fresh generation (run make regen)"; fail=$$((fail+1)); fi; \
	done; \
	for f in sparky_can.c sparky_can.h; do \
	  if diff -u firmware/proto/$$f $$tmp/proto/$$f; then echo "ok: firmware/proto/$$f matches data/sparky.dbc"; pass=$$((pass+1)); \
	  else echo "FAIL: firmware/proto/$$f differs from a fresh generation (run make regen)"; fail=$$((fail+1)); fi; \
	done; \
	if diff -u firmware/params/sparky_params_default.h $$tmp/sparky_params_default.h; then \
	  echo "ok: firmware/params/sparky_params_default.h matches data/sparky.params"; pass=$$((pass+1)); \
	else echo "FAIL: firmware/params/sparky_params_default.h differs (run make regen)"; fail=$$((fail+1)); fi; \
	if $(FW_PY) firmware/proto/gen_doc_tables.py --check data/sparky.dbc docs/protocol.md; then \
	  echo "ok: docs/protocol.md message tables match data/sparky.dbc"; pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	if $(FW_PY) -m cantools dump data/sparky.dbc > /dev/null; then echo "ok: cantools parses data/sparky.dbc"; pass=$$((pass+1)); \
	else echo "FAIL: cantools cannot parse data/sparky.dbc"; fail=$$((fail+1)); fi; \
	if $(FW_PY) firmware/proto/check_dbc_doc.py data/sparky.dbc; then echo "ok: every DBC signal has a unit or a comment, enums explained"; pass=$$((pass+1)); \
	else fail=$$((fail+1)); fi; \
	if python3 firmware/params/gen_params.py --dbc --check data/sparky.dbc; then \
	  echo "ok: data/sparky.dbc ParamId value tables match firmware/params/gen_params.py"; pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	if $(FW_PY) firmware/proto/check_param_ids.py data/sparky.dbc firmware/core/fw_params.h firmware/core/fw_params.c; then \
	  pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	if $(FW_PY) firmware/proto/test_dbc_tools.py data/sparky.dbc docs/protocol.md; then pass=$$((pass+1)); else fail=$$((fail+1)); fi; \
	dbcv=$$(sed -n 's/^VERSION "sparky-can \([0-9]*\.[0-9]*\)"$$/\1/p' data/sparky.dbc); \
	fwv=$$(sed -n 's/^#define FW_PROTOCOL_MAJOR \([0-9]*\)$$/\1/p' firmware/core/fw_core.h).$$(sed -n 's/^#define FW_PROTOCOL_MINOR \([0-9]*\)$$/\1/p' firmware/core/fw_core.h); \
	if [ -n "$$dbcv" ] && [ "$$dbcv" = "$$fwv" ]; then echo "ok: data/sparky.dbc VERSION $$dbcv is the firmware's protocol (fw_core.h)"; pass=$$((pass+1)); \
	else echo "FAIL: data/sparky.dbc VERSION '$$dbcv' is not the firmware's protocol '$$fwv' (FW_PROTOCOL_MAJOR/MINOR in firmware/core/fw_core.h)"; fail=$$((fail+1)); fi; \
	rm -rf $$tmp; echo "$$pass passed, $$fail failed"; test $$fail -eq 0
CHECK_TARGETS += check-proto

DEB_PACKAGES += python3-venv
