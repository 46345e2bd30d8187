# tests/fixedcost: instruction count of every call of every hot-path function
# under valgrind's callgrind, double and float builds (see run.sh, driver.c).
#
#   make fixed-cost     prints "FUNCTION: instructions per call: min N max N"
#                       per function, then the widest spread, last the
#                       runner's summary; fails if any function's count
#                       varies between inputs
#
# The driver links the library archives themselves.  Under SANITIZE=1 those
# are instrumented (ASan cannot run under valgrind, and its checks would
# branch), so the driver then links private, uninstrumented objects of the
# same lib/src sources built with the library's flags minus the sanitizer.
FC_CFLAGS := $(filter-out $(SAN_FLAGS),$(CFLAGS_COMMON)) -Ilib/include
FC_LDFLAGS := $(filter-out $(SAN_FLAGS),$(LDFLAGS))
FC_DIR := $(BUILD)/fixedcost
FC_DRIVER_D := $(BUILD)/tests/fixedcost-driver
FC_DRIVER_F := $(BUILD)/tests/fixedcost-driver-f32

ifeq ($(SANITIZE),1)
FC_LIB_D := $(patsubst lib/src/%.c,$(OBJ)/fixedcost/lib/d/%.o,$(wildcard lib/src/*.c))
FC_LIB_F := $(patsubst lib/src/%.c,$(OBJ)/fixedcost/lib/f/%.o,$(wildcard lib/src/*.c))
$(OBJ)/fixedcost/lib/d/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CC) $(FC_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(OBJ)/fixedcost/lib/f/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CC) $(FC_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
else
FC_LIB_D := $(SPARKY_A)
FC_LIB_F := $(SPARKY_F32_A)
endif

# -fno-optimize-sibling-calls: each wrapper really calls and returns, so
# callgrind sees it enter and leave.
$(OBJ)/fixedcost/driver-d.o: tests/fixedcost/driver.c
	@mkdir -p $(@D)
	$(CC) $(FC_CFLAGS) -fno-optimize-sibling-calls $(DEPFLAGS) -c $< -o $@
$(OBJ)/fixedcost/driver-f.o: tests/fixedcost/driver.c
	@mkdir -p $(@D)
	$(CC) $(FC_CFLAGS) -fno-optimize-sibling-calls -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@
# The debug information is stripped from the linked driver (the code is
# untouched): callgrind then dumps function-level costs only, which makes the
# 15,000 dumps per precision about five times cheaper.
$(FC_DRIVER_D): $(OBJ)/fixedcost/driver-d.o $(FC_LIB_D)
	@mkdir -p $(@D)
	$(CC) $(FC_LDFLAGS) -o $@ $^ -lm
	objcopy --strip-debug $@
$(FC_DRIVER_F): $(OBJ)/fixedcost/driver-f.o $(FC_LIB_F)
	@mkdir -p $(@D)
	$(CC) $(FC_LDFLAGS) -o $@ $^ -lm
	objcopy --strip-debug $@

.PHONY: fixed-cost fixedcost-drivers
fixedcost-drivers: $(FC_DRIVER_D) $(FC_DRIVER_F)
ALL_TARGETS += fixedcost-drivers
fixed-cost: $(FC_DRIVER_D) $(FC_DRIVER_F)
	tests/fixedcost/run.sh $(FC_DIR) $(FC_DRIVER_D) $(FC_DRIVER_F)
CHECK_TARGETS += fixed-cost
DEB_PACKAGES += valgrind binutils
