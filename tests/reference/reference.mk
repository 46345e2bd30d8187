# tests/reference: the Eigen cross-check.  Eqs. 1-8 plus Coulomb friction (or
# the rest condition) as a dense 9x9 system solved with Eigen for 40,000
# random parameter sets x 3 directions, compared with sparky_forward (double).
#
#   make check-reference
REF_EIGEN_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags eigen3 2>/dev/null || echo -I/usr/include/eigen3))
REF_CXXFLAGS := -std=c++17 $(OPT) -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -Wshadow \
                -Werror -ffp-contract=off $(SAN_FLAGS) -Ilib/include $(REF_EIGEN_CFLAGS)
REF_OBJ := $(OBJ)/tests/reference/reference.o
REF_BIN := $(BUILD)/tests/reference-eigen

$(REF_OBJ): tests/reference/reference.cpp
	@mkdir -p $(@D)
	$(CXX) $(REF_CXXFLAGS) $(DEPFLAGS) -c $< -o $@
$(REF_BIN): $(REF_OBJ) $(SPARKY_A)
	@mkdir -p $(@D)
	$(CXX) $(LDFLAGS) -o $@ $(REF_OBJ) $(SPARKY_A) -lm

.PHONY: reference-tests check-reference
reference-tests: $(REF_BIN)
ALL_TARGETS += reference-tests
check-reference: $(REF_BIN)
	$(REF_BIN)
CHECK_TARGETS += check-reference
DEB_PACKAGES += libeigen3-dev g++ pkg-config
