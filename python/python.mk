# python/: the sparky Python package (libsparky from numpy; sparky.can, a
# client of the motor controller over python-can and cantools).
#
#   make python        build the wheel (build/python/dist) and install it into
#                      build/venv, the project's venv (firmware/firmware.mk's
#                      FW_VENV, which has cantools and python-can pinned)
#   make check-python  pytest over python/tests (the package against the CLI
#                      and the float build, every error path, broadcasting;
#                      sparky.can against the firmware core as a simulated
#                      node), and mypy --strict (in CHECK_TARGETS)
#
# Users install it with `pip install python/` (numpy and setuptools from
# PyPI; the library's sources are compiled in, nothing needs building first).

PY_VENV := $(FW_VENV)
PY_PY := $(FW_PY)
PY_REQ := python/requirements.txt
PY_OUT := $(abspath $(BUILD))/python
PY_SRC := python/setup.py python/pyproject.toml $(wildcard python/src/sparky/*.py) \
          $(wildcard python/src/sparky/*.pyi) $(wildcard python/src/sparky/*.[ch]) \
          $(LIB_SRC) $(LIB_HDR) $(FW_CORE_SRC) $(FW_PROTO_SRC) $(FW_HDR) \
          data/sparky.params data/sparky.dbc

$(PY_VENV)/.python-deps-ok: $(PY_REQ) $(FW_VENV)/.cantools-ok
	$(PY_VENV)/bin/pip install --quiet --disable-pip-version-check -r $(PY_REQ)
	@touch $@

$(PY_VENV)/.sparky-python-ok: $(PY_VENV)/.python-deps-ok $(PY_SRC)
	@rm -rf $(PY_OUT)/dist
	SPARKY_PY_BUILD_DIR=$(PY_OUT) $(PY_PY) -m pip wheel --quiet --disable-pip-version-check \
	  --no-build-isolation --no-deps -w $(PY_OUT)/dist python/
	$(PY_PY) -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps \
	  $(PY_OUT)/dist/sparky_dyn-*.whl
	@touch $@

.PHONY: python check-python
python: $(PY_VENV)/.sparky-python-ok

# The tests run the installed wheel (not the source tree) from python/tests;
# mypy --strict is one of them (tests/test_typing.py), so pytest's summary is
# the suite's.
check-python: python $(BIN)/sparky-dyn $(SPARKY_F32_A)
	cd python && SPARKY_DYN=$(abspath $(BIN))/sparky-dyn SPARKY_SOURCE_ROOT=$(abspath .) \
	  SPARKY_LIBDIR=$(abspath $(LIBDIR)) \
	  MYPY_CACHE_DIR=$(PY_OUT)/mypy-cache $(abspath $(PY_PY)) -m pytest -q -p no:cacheprovider tests
CHECK_TARGETS += check-python

.PHONY: install-python-note
install-python-note:
	@echo "The Python package is not installed by make install: pip install python/ (into your venv)"
INSTALL_TARGETS += install-python-note

# check-cli-docs runs the README's Python example with the installed package
# (not in the sanitized pass, which has no venv of its own: skipped there).
ifneq ($(SANITIZE),1)
check-cli-docs: python
endif

# make bench runs bench/python_bench.py with the installed package
# (bench/RESULTS.md section 8); bench-python runs it alone and prints it.
bench: python
.PHONY: bench-python
bench-python: python $(BIN)/sparky-dyn
	$(PY_PY) bench/python_bench.py --cli $(BIN)/sparky-dyn --markdown
