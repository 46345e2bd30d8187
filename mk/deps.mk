# Debian packages the build and the tests need.  `make deps` installs the
# missing ones with apt-get when run as root, and otherwise prints the exact
# command and fails.  Other fragments append to DEB_PACKAGES.
DEB_PACKAGES += build-essential pkg-config libsundials-dev check libeigen3-dev valgrind \
                gnuplot-nox can-utils libinih-dev python3 python3-venv

.PHONY: deps deps-check
deps deps-check:
	@./mk/install-deps.sh $(sort $(DEB_PACKAGES))
