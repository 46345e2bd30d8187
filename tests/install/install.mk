# tests/install/: `make install` into a temporary PREFIX, and the installed
# tree used as its users would (pkg-config sparky / sparky_f32, the default
# Sparky's header, the CLI, sparky-fw, the DBC).
.PHONY: check-install
check-install: all
	@tests/install/check-install.sh "$(MAKE)" "$(CC)" "$(CXX)" "$(SAN_FLAGS)"
CHECK_TARGETS += check-install
DEB_PACKAGES += pkg-config man-db
