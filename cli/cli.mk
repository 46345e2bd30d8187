# cli/: the sparky-dyn command (see cli/sparky-dyn.1).
#
#   make sparky-dyn     build $(BIN)/sparky-dyn
#   make run            default Sparky simulation + push-pull comparison into $(BUILD)/out/
#   make install-cli    binary, man page, default parameters (INSTALL_TARGETS)
#
# The `can` subcommand's sources live in cli/can/ (another part of the tree):
# every cli/can/*.c present is compiled and linked; cli/can/can.mk, if present,
# may add CLI_CAN_CFLAGS and CLI_CAN_LDLIBS.

-include cli/can/can.mk
comma := ,

# SUNDIALS_PREFIX=DIR builds against a SUNDIALS installed under DIR (DIR/include,
# SUNDIALS_LIBDIR = DIR/lib), e.g. a newer release built from source, instead
# of Debian's; the program finds those libraries through its rpath.
SUNDIALS_PREFIX ?=
SUNDIALS_LIBDIR ?= $(SUNDIALS_PREFIX)/lib
SUNDIALS_CFLAGS := $(if $(SUNDIALS_PREFIX),-isystem $(SUNDIALS_PREFIX)/include)
SUNDIALS_CONFIG_H := $(if $(SUNDIALS_PREFIX),$(SUNDIALS_PREFIX)/include,/usr/include)/sundials/sundials_config.h
SUNDIALS_MAJOR := $(shell sed -n 's/^\#define SUNDIALS_VERSION_MAJOR //p' $(SUNDIALS_CONFIG_H) 2>/dev/null)
SUNDIALS_LIBS := $(if $(SUNDIALS_PREFIX),-L$(SUNDIALS_LIBDIR) -Wl$(comma)-rpath$(comma)$(SUNDIALS_LIBDIR)) \
                 -lsundials_cvode -lsundials_nvecserial -lsundials_sunnonlinsolfixedpoint
ifneq ($(filter-out 0 1 2 3 4 5 6,$(SUNDIALS_MAJOR)),)
SUNDIALS_LIBS += -lsundials_core
endif
INIH_CFLAGS := $(shell pkg-config --cflags inih 2>/dev/null)
INIH_LIBS := $(or $(shell pkg-config --libs inih 2>/dev/null),-linih)

CLI_SRC := $(filter-out cli/main.c,$(wildcard cli/*.c))
CLI_CAN_SRC := $(wildcard cli/can/*.c)
CLI_HDR := $(wildcard cli/*.h) $(wildcard cli/can/*.h) lib/include/sparky/sparky.h
CLI_DATADIR := $(PREFIX)/share/sparky-dyn
CLI_CXX_SRC := $(wildcard cli/*.cc)
CLI_CFLAGS := $(CFLAGS_COMMON) -D_GNU_SOURCE -Ilib/include -Icli $(INIH_CFLAGS) $(SUNDIALS_CFLAGS) \
              -DSPARKY_DYN_DATADIR='"$(CLI_DATADIR)"' -DSPARKY_DYN_SRCDATA='"$(CURDIR)/data"' -DSPARKY_DYN_BUILDBIN='"$(abspath $(BIN))"'
# C++ only where the standard library has what C lacks: cli/fmt_shortest.cc
# (std::to_chars, shortest round-trip digits); no exceptions, no RTTI.
CLI_CXXFLAGS := $(filter-out -std=c11,$(CFLAGS_COMMON)) -std=c++17 -fno-exceptions -fno-rtti -Icli
# libstdc++ from its static archive: the shared library's loading and start-up
# cost every sparky-dyn run about 1 ms (callgrind, `eval`: 0.59 -> 2.33 million
# instructions); the archive links in only what fmt_shortest uses (~180 kB).
CLI_LIBSTDCXX := $(shell p=$$($(CXX) -print-file-name=libstdc++.a 2>/dev/null); test -f "$$p" && echo "$$p" || echo -lstdc++)
CLI_LDLIBS := $(SPARKY_A) $(SUNDIALS_LIBS) $(INIH_LIBS) $(CLI_CAN_LDLIBS) $(CLI_LIBSTDCXX) -lm

CLI_OBJ := $(patsubst cli/%.c,$(OBJ)/cli/%.o,$(CLI_SRC)) $(patsubst cli/%.cc,$(OBJ)/cli/%.o,$(CLI_CXX_SRC))
CLI_CAN_OBJ := $(patsubst cli/can/%.c,$(OBJ)/cli/can/%.o,$(CLI_CAN_SRC))
CLI_MAIN_OBJ := $(OBJ)/cli/main.o
# Everything but main(): the Check tests link against this.
CLI_CORE_A := $(OBJ)/cli/libsparkydyn.a

$(OBJ)/cli/%.o: cli/%.c $(CLI_HDR) cli/cli.mk
	@mkdir -p $(@D)
	$(CC) $(CLI_CFLAGS) -c $< -o $@
$(OBJ)/cli/%.o: cli/%.cc $(CLI_HDR) cli/cli.mk
	@mkdir -p $(@D)
	$(CXX) $(CLI_CXXFLAGS) -c $< -o $@
$(OBJ)/cli/can/%.o: cli/can/%.c $(CLI_HDR) cli/cli.mk
	@mkdir -p $(@D)
	$(CC) $(CLI_CFLAGS) -Icli/can $(CLI_CAN_CFLAGS) -c $< -o $@

$(CLI_CORE_A): $(CLI_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# The CAN objects go into their own archive.  When a cli/can/*.c defines the
# entry point, -u cli_can_main pulls that member (and what it needs); cmd_can.c
# refers to it weakly, so while cli/can/ has no entry point the command still
# links and `can` says "built without CAN tools".
CLI_CAN_A := $(OBJ)/cli/libsparkydyn_can.a
CLI_CAN_ENTRY := $(if $(CLI_CAN_SRC),$(shell grep -l '^int cli_can_main' $(CLI_CAN_SRC) 2>/dev/null))
$(CLI_CAN_A): $(CLI_CAN_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

$(BIN)/sparky-dyn: $(CLI_MAIN_OBJ) $(CLI_CAN_A) $(CLI_CORE_A) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CC) $(LDFLAGS) $(if $(CLI_CAN_ENTRY),-Wl$(comma)-u$(comma)cli_can_main) -o $@ $(CLI_MAIN_OBJ) $(CLI_CAN_A) $(CLI_CORE_A) $(CLI_LDLIBS)

.PHONY: sparky-dyn install-cli run-main
sparky-dyn: $(BIN)/sparky-dyn
ALL_TARGETS += sparky-dyn
DEB_PACKAGES += libsundials-dev libinih-dev gnuplot-nox pkg-config

install-cli: $(BIN)/sparky-dyn
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(CLI_DATADIR)
	install -m 755 $(BIN)/sparky-dyn $(DESTDIR)$(PREFIX)/bin/sparky-dyn
	install -m 644 cli/sparky-dyn.1 $(DESTDIR)$(PREFIX)/share/man/man1/sparky-dyn.1
	install -m 644 data/sparky.params $(DESTDIR)$(CLI_DATADIR)/sparky.params
INSTALL_TARGETS += install-cli

# The README's main job: a default Sparky simulation and the push-pull
# comparison, CSV and PNG into $(BUILD)/out/, and a short summary.
RUN_OUT := $(BUILD)/out
run-main: $(BIN)/sparky-dyn
	@mkdir -p $(RUN_OUT)
	@echo "== simulate: track 0.5 m/s pushing the default box (theta 1.2, phi 0.3) for 3 s"
	$(BIN)/sparky-dyn simulate --verbose --track-velocity 0.5 --gain 4 --theta 1.2 --phi 0.3 \
	  --duration 3 --dt-out 0.01 --output $(RUN_OUT)/simulate.csv --plot $(RUN_OUT)/simulate.png
	@echo "== push-pull: best feasible acceleration of each strategy, object mass 5..60 kg"
	$(BIN)/sparky-dyn push-pull --verbose --vary M=5:60:56 \
	  --output $(RUN_OUT)/push-pull.csv --plot $(RUN_OUT)/push-pull.png
	@echo "== envelope: lift-push over theta x phi"
	$(BIN)/sparky-dyn envelope --verbose --mode lift-push \
	  --output $(RUN_OUT)/envelope.csv --plot $(RUN_OUT)/envelope.png
	@echo "== wrote $(RUN_OUT)/simulate.csv simulate.png push-pull.csv push-pull.png envelope.csv envelope.png"
