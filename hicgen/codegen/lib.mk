# lib.mk -- `make lib` and `make install` for one generated controller folder: plain make and cc, no
# Python (the folder's build.mk carries the flags of hicgen/codegen/build.py, rendered by `make generate`).
# Called by the top-level Makefile once per robot:
#   $(MAKE) -f hicgen/codegen/lib.mk GEN=generated/<robot> OUT=build/lib/<robot> lib|install PREFIX=... [DESTDIR=...]
# Layout installed: see hicgen/codegen/install.py.
GEN     ?= generated/lwr4plus
OUT     ?= build/lib/$(notdir $(GEN))
PREFIX  ?= /usr/local
DESTDIR ?=
CC      ?= cc
AR      ?= ar
INSTALL ?= install

ifeq ($(wildcard $(GEN)/build.mk),)
$(error $(GEN)/build.mk is missing: not a generated controller folder of this hicgen (run `make generate ROBOT=...`))
endif
include $(GEN)/build.mk

SONAME  := lib$(HICGEN_LIB).so.$(HICGEN_ABI_VERSION)
SO      := $(OUT)/$(SONAME)
SO_LINK := $(OUT)/lib$(HICGEN_LIB).so
A       := $(OUT)/lib$(HICGEN_LIB).a
OBJS    := $(patsubst %.c,$(OUT)/obj/%.o,$(HICGEN_SOURCES))
DEPS    := $(addprefix $(GEN)/,$(HICGEN_HEADERS) build.mk)

.PHONY: lib install
lib: $(SO) $(SO_LINK) $(A)

$(OUT)/obj/%.o: $(GEN)/%.c $(DEPS)
	@mkdir -p $(dir $@)
	$(CC) $(HICGEN_CFLAGS) $(HICGEN_OPT) -I$(GEN) -c $< -o $@

$(SO): $(OBJS)
	$(CC) -shared $(HICGEN_LDFLAGS) -Wl,-soname,$(SONAME) -o $@ $(OBJS) $(HICGEN_LDLIBS)

$(SO_LINK): $(SO)
	ln -sf $(SONAME) $@

$(A): $(OBJS)
	rm -f $@
	$(AR) rcs $@ $(OBJS)

INC   := $(DESTDIR)$(PREFIX)/include/hicgen
LIB   := $(DESTDIR)$(PREFIX)/lib
CMAKE := $(LIB)/cmake/$(HICGEN_LIB)
SHARE := $(DESTDIR)$(PREFIX)/share/hicgen/$(HICGEN_ROBOT)

install: lib
	$(INSTALL) -d $(INC) $(LIB)/pkgconfig $(CMAKE) $(SHARE)
	$(INSTALL) -m 644 $(addprefix $(GEN)/,$(HICGEN_HEADERS)) $(INC)/
	$(INSTALL) -m 755 $(SO) $(LIB)/
	ln -sf $(SONAME) $(LIB)/lib$(HICGEN_LIB).so
	$(INSTALL) -m 644 $(A) $(LIB)/
	sed 's|^prefix=.*|prefix=$(abspath $(PREFIX))|' $(GEN)/$(HICGEN_LIB).pc > $(LIB)/pkgconfig/$(HICGEN_LIB).pc
	chmod 644 $(LIB)/pkgconfig/$(HICGEN_LIB).pc
	$(INSTALL) -m 644 $(GEN)/$(HICGEN_LIB)Config.cmake $(GEN)/$(HICGEN_LIB)ConfigVersion.cmake $(CMAKE)/
	$(INSTALL) -m 644 $(GEN)/scene.xml $(GEN)/manifest.json $(SHARE)/
