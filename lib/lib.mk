# lib/: the dynamics library, built twice: double (libsparky) and float
# (libsparky_f32).  Static and shared.
LIB_SRC := $(wildcard lib/src/*.c)
# The headers, for firmware/stm32.mk's Cortex-M4F objects (the host
# objects' header dependencies are generated: DEPFLAGS, in the Makefile).
LIB_HDR := $(wildcard lib/include/sparky/*.h) $(wildcard lib/src/*.h)
LIB_CFLAGS := $(CFLAGS_COMMON) -Ilib/include -fPIC

LIB_OBJ_D := $(patsubst lib/src/%.c,$(OBJ)/lib/d/%.o,$(LIB_SRC))
LIB_OBJ_F := $(patsubst lib/src/%.c,$(OBJ)/lib/f/%.o,$(LIB_SRC))

SPARKY_A := $(LIBDIR)/libsparky.a
SPARKY_F32_A := $(LIBDIR)/libsparky_f32.a
SPARKY_SO := $(LIBDIR)/libsparky.so.$(shell sed -n 's/^#define SPARKY_VERSION_MAJOR //p' lib/include/sparky/sparky.h)
SPARKY_F32_SO := $(LIBDIR)/libsparky_f32.so.$(shell sed -n 's/^#define SPARKY_VERSION_MAJOR //p' lib/include/sparky/sparky.h)

$(OBJ)/lib/d/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CC) $(LIB_CFLAGS) $(DEPFLAGS) -c $< -o $@
$(OBJ)/lib/f/%.o: lib/src/%.c
	@mkdir -p $(@D)
	$(CC) $(LIB_CFLAGS) -DSPARKY_SINGLE $(DEPFLAGS) -c $< -o $@

$(SPARKY_A): $(LIB_OBJ_D)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(SPARKY_F32_A): $(LIB_OBJ_F)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(SPARKY_SO): $(LIB_OBJ_D)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,$(notdir $@) $(LDFLAGS) -o $@ $^
	ln -sf $(notdir $@) $(LIBDIR)/libsparky.so
$(SPARKY_F32_SO): $(LIB_OBJ_F)
	@mkdir -p $(@D)
	$(CC) -shared -Wl,-soname,$(notdir $@) $(LDFLAGS) -o $@ $^
	ln -sf $(notdir $@) $(LIBDIR)/libsparky_f32.so

SPARKY_VERSION := $(shell sed -n 's/^\#define SPARKY_VERSION_STRING "\(.*\)"/\1/p' lib/include/sparky/sparky.h)

# pkg-config: sparky (double) and sparky_f32 (float, -DSPARKY_SINGLE).  The
# build tree's copies point at the build tree; `make install` writes them
# for the install-time PREFIX.
SPARKY_PC := $(LIBDIR)/pkgconfig/sparky.pc $(LIBDIR)/pkgconfig/sparky_f32.pc
$(LIBDIR)/pkgconfig/%.pc: lib/%.pc.in lib/include/sparky/sparky.h
	@mkdir -p $(@D)
	sed -e 's|^prefix=.*|prefix=$(abspath $(BUILD))|' -e 's|^includedir=.*|includedir=$(abspath lib/include)|' \
	    -e 's|@VERSION@|$(SPARKY_VERSION)|g' $< > $@

.PHONY: lib
lib: $(SPARKY_A) $(SPARKY_F32_A) $(SPARKY_SO) $(SPARKY_F32_SO) $(SPARKY_PC)
ALL_TARGETS += lib

.PHONY: install-lib
install-lib: lib
	install -d $(DESTDIR)$(PREFIX)/include/sparky $(DESTDIR)$(PREFIX)/lib/pkgconfig
	install -m 644 lib/include/sparky/*.h $(DESTDIR)$(PREFIX)/include/sparky/
	@# the default Sparky as C (generated from data/sparky.params, the one source)
	install -m 644 firmware/params/sparky_params_default.h $(DESTDIR)$(PREFIX)/include/sparky/
	install -m 644 $(SPARKY_A) $(SPARKY_F32_A) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(SPARKY_SO) $(SPARKY_F32_SO) $(DESTDIR)$(PREFIX)/lib/
	ln -sf $(notdir $(SPARKY_SO)) $(DESTDIR)$(PREFIX)/lib/libsparky.so
	ln -sf $(notdir $(SPARKY_F32_SO)) $(DESTDIR)$(PREFIX)/lib/libsparky_f32.so
	for pc in sparky sparky_f32; do \
	  sed -e 's|@PREFIX@|$(PREFIX)|g' -e 's|@VERSION@|$(SPARKY_VERSION)|g' lib/$$pc.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/$$pc.pc; \
	done
INSTALL_TARGETS += install-lib
