# The one entry point: make | make test | make run | make bench | make clean.
# Every target does its own set-up first (Debian packages, .venv).

SHELL := /bin/bash
BUILD := build
VENV := .venv
PY := $(VENV)/bin/python
APT_PACKAGES := g++ make libeigen3-dev python3-dev python3-venv libcmocka-dev \
	gcc-arm-none-eabi libnewlib-arm-none-eabi valgrind \
	cyclonedds-dev cyclonedds-tools libcyaml-dev socat rt-tests stress-ng clang libclang-rt-14-dev \
	cmake pkg-config
# installed without their recommended packages (QEMU's would bring a GUI)
APT_PACKAGES_BARE := qemu-system-arm

# The C99 control library: strict warnings, a double and a float build.
CC ?= gcc
LIB_WARN := -std=c99 -Wall -Wextra -Werror -pedantic -Wconversion -Wdouble-promotion -Wshadow
LIB_SRC := $(wildcard lib/src/*.c)
LIB_HDR := $(wildcard lib/include/svsdp/*.h)
LIB_SRC_HDR := $(wildcard lib/src/*.h)
LIB_TESTS := $(wildcard lib/tests/test_*.c)
REALS := double float
real_flag = $(if $(filter float,$(1)),-DSVSDP_REAL_FLOAT,)
lib_objs = $(patsubst lib/src/%.c,$(BUILD)/obj/$(1)/%.o,$(LIB_SRC))
LIB_ARCHIVES := $(foreach r,$(REALS),$(BUILD)/lib/libsvsdp_$(r).a)
LIB_TEST_BINS := $(foreach r,$(REALS),$(patsubst lib/tests/%.c,$(BUILD)/lib-tests/$(r)/%,$(LIB_TESTS)))
SANITIZE := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
ARM_CC := arm-none-eabi-gcc
ARM_FLAGS := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -Os \
	-ffunction-sections -fdata-sections -DSVSDP_REAL_FLOAT

CXX ?= g++
CXXFLAGS_PLANT := -std=c++17 -O3 -fno-math-errno -fPIC -Wall -Wextra -Werror -pedantic \
	-Iharness/plant/include -Ihosted/include -isystem /usr/include/eigen3
PLANT_SRC := $(wildcard harness/plant/src/*.cpp)
PLANT_HDR := harness/plant/include/svsdp_plant.h harness/plant/include/svsdp_vcd.h $(wildcard harness/plant/src/*.hpp) \
	hosted/include/svsdp_hosted/plant_params.h
PLANT_OBJ := $(patsubst harness/plant/src/%.cpp,$(BUILD)/obj/plant/%.o,$(PLANT_SRC))
PLANT_LIB := $(BUILD)/lib/libsvsdp_plant.a

# The hosted layer (C11, POSIX, libcyaml): what a run is, for the runtime
# and the harness alike: the configuration documents and their tables, the
# design from them, the scenario's program; the closed-loop rollout (it
# needs the plant: the harness's native module only).
HOSTED_CFLAGS := -std=c11 -O2 -g -fPIC -Wall -Wextra -Werror -pedantic -Wshadow -D_GNU_SOURCE \
	-Ilib/include -Ihosted/include -Iharness/plant/include
HOSTED_HDR := $(wildcard hosted/include/svsdp_hosted/*.h hosted/src/*.h)
HOSTED_SRC := $(filter-out hosted/src/rollout.c,$(wildcard hosted/src/*.c))
HOSTED_OBJ := $(patsubst hosted/src/%.c,$(BUILD)/obj/hosted/%.o,$(HOSTED_SRC))
HOSTED_LIB := $(BUILD)/lib/libsvsdp_hosted.a
ROLLOUT_OBJ := $(BUILD)/obj/hosted/rollout.o

# The CANopen master core (C11, frame level, no I/O): unit tests under
# ASan + UBSan, and a shared object for the cross-check against
# python-canopen (tests/test_canopen_core.py, cffi ABI mode).
CO_CFLAGS := -std=c11 -O2 -g -fPIC -Wall -Wextra -Werror -pedantic -Wshadow -Wconversion -Iruntime/canopen/include
CO_SRC := $(wildcard runtime/canopen/src/*.c)
CO_HDR := $(wildcard runtime/canopen/include/co/*.h)
CO_TESTS := $(wildcard runtime/tests/test_co_*.c)
CO_TEST_BINS := $(patsubst runtime/tests/%.c,$(BUILD)/tests/%,$(CO_TESTS))
CO_TEST_SO := $(BUILD)/lib/libsvsdp_canopen_test.so

# The cyclic runtime (C11, POSIX): its own sources, the code generated from
# the DBC (cantools) and the IDL (idlc), the library, the plant (sim I/O).
RUNTIME_SRC := $(filter-out runtime/src/rt_io_sim.c,$(wildcard runtime/src/*.c))
RUNTIME_HDR := $(wildcard runtime/src/*.h)
RUNTIME_OBJ := $(patsubst runtime/src/%.c,$(BUILD)/obj/runtime/%.o,$(RUNTIME_SRC))
GEN := $(BUILD)/gen
GEN_SRC := $(GEN)/svsdp_dbc.c $(GEN)/svsdp.c
GEN_OBJ := $(GEN)/svsdp_dbc.o $(GEN)/svsdp.o
RUNTIME_BIN := $(BUILD)/bin/svsdp-runtime
# the sim driver and the plant: loaded by the runtime only for --io sim
IO_SIM_SO := $(BUILD)/lib/svsdp-io-sim.so
RUNTIME_CFLAGS := -std=c11 -O2 -g -fPIC -Wall -Wextra -Werror -pedantic -Wshadow -D_GNU_SOURCE \
	-Iruntime/src -Iruntime/canopen/include -Ilib/include -Ihosted/include -I$(GEN)

.PHONY: all deps deps-apt deps-venv lib lib-test lib-arm lib-abi install test-target bench-target target-elf runtime runtime-test test run bench sweep clean fuzz fuzz-smoke
# keep intermediate objects (the sanitizer objects are only prerequisites)
.SECONDARY:

LIB_EXT_STAMPS := $(foreach r,$(REALS),$(BUILD)/.lib-cffi-$(r))
# The field tables of the public structs, from the headers, for the C tests.
LIB_FIELDS := $(BUILD)/gen-lib/svsdp_fields.h

all: deps lib $(LIB_EXT_STAMPS) $(RUNTIME_BIN) $(IO_SIM_SO) $(CO_TEST_SO)

deps: deps-apt deps-venv

# Install the Debian packages that are missing (sudo when not root).
deps-apt:
	@missing=""; bare=""; for p in $(APT_PACKAGES) $(APT_PACKAGES_BARE); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" && continue; \
	  case " $(APT_PACKAGES_BARE) " in *" $$p "*) bare="$$bare $$p";; *) missing="$$missing $$p";; esac; \
	done; \
	if [ -n "$$missing$$bare" ]; then \
	  sudo=""; [ "$$(id -u)" -eq 0 ] || sudo=sudo; \
	  echo "deps: installing$$missing$$bare"; \
	  $$sudo apt-get update -qq; \
	  [ -z "$$missing" ] || DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq $$missing; \
	  [ -z "$$bare" ] || DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends $$bare; \
	fi

deps-venv: $(VENV)/.stamp

$(VENV)/.stamp: requirements.txt pyproject.toml
	@[ -x $(PY) ] || python3 -m venv $(VENV)
	$(PY) -m pip install -q -r requirements.txt
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	@touch $@

$(BUILD)/obj/plant/%.o: harness/plant/src/%.cpp $(PLANT_HDR)
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS_PLANT) -c $< -o $@

# rm first: `ar r` keeps members whose source is gone (a stale object
# defining the same symbol with an old struct layout)
$(PLANT_LIB): $(PLANT_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	ar rcs $@ $^

$(BUILD)/obj/hosted/%.o: hosted/src/%.c $(HOSTED_HDR) $(LIB_HDR) $(PLANT_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(HOSTED_CFLAGS) -c $< -o $@

$(HOSTED_LIB): $(HOSTED_OBJ)
	@mkdir -p $(dir $@)
	rm -f $@
	ar rcs $@ $^

lib: $(LIB_ARCHIVES)

# Library objects: host (PIC, for cffi), sanitizer (unit tests), ARM.
# The host objects are PIC but linked statically, never interposed:
# -fno-semantic-interposition lets gcc inline a public function into its
# callers in the same file (svsdp_motion_schedule, svsdp_level_reference).
# -O3: 7 % fewer instructions per controller step than -O2, the same results
# (no reassociation without -ffast-math). -fno-math-errno: sqrt is one
# instruction without the errno branch, and gcc may share it between two
# calls with the same argument; the library never reads errno, the results
# are the same (1537 -> 1521 instructions per controller step).
# -fno-tree-vectorize: gcc's SLP packs the controller's scalar doubles into
# vector registers and back (more instructions, more spills, the same
# arithmetic): 1471 -> 1452 instructions per controller step.
define LIB_RULES
$(BUILD)/obj/$(1)/%.o: lib/src/%.c $(LIB_HDR) $(LIB_SRC_HDR)
	@mkdir -p $$(dir $$@)
	$(CC) $(LIB_WARN) -O3 -fPIC -fno-semantic-interposition -fno-math-errno -fno-tree-vectorize $(call real_flag,$(1)) -Ilib/include -c $$< -o $$@

$(BUILD)/lib/libsvsdp_$(1).a: $(call lib_objs,$(1))
	@mkdir -p $$(dir $$@)
	rm -f $$@
	ar rcs $$@ $$^

$(BUILD)/.lib-cffi-$(1): $(BUILD)/lib/libsvsdp_$(1).a $(LIB_HDR) bindings/build_lib.py bindings/cdef.py $(VENV)/.stamp \
		$(if $(filter double,$(1)),$(HOSTED_LIB) $(ROLLOUT_OBJ) $(PLANT_LIB) $(HOSTED_HDR) $(PLANT_HDR))
	$(PY) bindings/build_lib.py $(1) $(BUILD)/cffi-lib-$(1) \
	  $(if $(filter double,$(1)),$(ROLLOUT_OBJ) $(HOSTED_LIB) $(PLANT_LIB)) $(BUILD)/lib/libsvsdp_$(1).a
	install -m 755 $(BUILD)/cffi-lib-$(1)/svsdp/_lib_$(1)*.so harness/svsdp/
	@touch $$@

$(BUILD)/obj/$(1)-san/%.o: lib/src/%.c $(LIB_HDR) $(LIB_SRC_HDR)
	@mkdir -p $$(dir $$@)
	$(CC) $(LIB_WARN) -O1 -g $(SANITIZE) $(call real_flag,$(1)) -Ilib/include -c $$< -o $$@

$(BUILD)/lib-tests/$(1)/%: lib/tests/%.c $(patsubst lib/src/%.c,$(BUILD)/obj/$(1)-san/%.o,$(LIB_SRC)) $(LIB_HDR) $(wildcard lib/tests/*.h) \
		$(LIB_FIELDS)
	@mkdir -p $$(dir $$@)
	$(CC) $(LIB_WARN) -Wno-conversion -O1 -g $(SANITIZE) $(call real_flag,$(1)) -Ilib/include -Ilib/tests -I$(dir $(LIB_FIELDS)) \
	  $$< $(patsubst lib/src/%.c,$(BUILD)/obj/$(1)-san/%.o,$(LIB_SRC)) -lcmocka -lm -o $$@
endef
$(foreach r,$(REALS),$(eval $(call LIB_RULES,$(r))))

# The library's version: the three lines of svsdp/version.h, its one source.
lib_version_part = $(shell sed -n 's/^.define SVSDP_VERSION_$(1) \([0-9]*\)$$/\1/p' lib/include/svsdp/version.h)
LIB_VERSION := $(call lib_version_part,MAJOR).$(call lib_version_part,MINOR).$(call lib_version_part,PATCH)
ifneq ($(words $(subst ., ,$(LIB_VERSION))),3)
$(error lib/include/svsdp/version.h: no SVSDP_VERSION_MAJOR/MINOR/PATCH lines read)
endif

# `make install [PREFIX=/usr/local] [DESTDIR=]`: the library for embedding
# (README.md, "Embedding the library"): the headers, both archives, a
# pkg-config file for each (svsdp-double, svsdp-float) and the CMake package
# (find_package(svsdp), targets svsdp::double and svsdp::float). DESTDIR
# stages the files (GNU conventions): the .pc files still name PREFIX.
PREFIX ?= /usr/local
INSTALL_LIBDIR := $(DESTDIR)$(PREFIX)/lib
CMAKE_PKG := $(BUILD)/cmake/svsdpConfig.cmake $(BUILD)/cmake/svsdpConfigVersion.cmake
# the archives' pointer size, for the CMake version file's check
LIB_POINTER_SIZE = $(shell echo __SIZEOF_POINTER__ | $(CC) -E -P -x c -)

$(CMAKE_PKG) &: lib/cmake/svsdp-package.cmake lib/cmake/svsdpConfig.cmake.in lib/include/svsdp/version.h
	cmake -DSVSDP_VERSION=$(LIB_VERSION) -DSVSDP_POINTER_SIZE=$(LIB_POINTER_SIZE) -DOUT=$(BUILD)/cmake \
	  -P lib/cmake/svsdp-package.cmake

install: $(LIB_ARCHIVES) $(CMAKE_PKG) lib/pkgconfig/svsdp.pc.in
	install -d $(DESTDIR)$(PREFIX)/include/svsdp $(INSTALL_LIBDIR)/pkgconfig $(INSTALL_LIBDIR)/cmake/svsdp
	install -m 644 $(LIB_HDR) $(DESTDIR)$(PREFIX)/include/svsdp/
	install -m 644 $(LIB_ARCHIVES) $(INSTALL_LIBDIR)/
	@set -e; for r in $(REALS); do \
	  flags=""; [ $$r = float ] && flags=" -DSVSDP_REAL_FLOAT"; \
	  sed -e 's|@PREFIX@|$(PREFIX)|' -e "s|@REAL@|$$r|g" -e "s|@REAL_CFLAGS@|$$flags|" \
	    -e 's|@VERSION@|$(LIB_VERSION)|' lib/pkgconfig/svsdp.pc.in > $(INSTALL_LIBDIR)/pkgconfig/svsdp-$$r.pc; \
	  echo "installed $(INSTALL_LIBDIR)/pkgconfig/svsdp-$$r.pc"; \
	done
	install -m 644 $(CMAKE_PKG) $(INSTALL_LIBDIR)/cmake/svsdp/

# Library unit tests (cmocka), double and float, under ASan + UBSan.
lib-test: deps-apt $(LIB_TEST_BINS)
	@set -e; for t in $(LIB_TEST_BINS); do echo "== $$t"; $$t; done

$(LIB_FIELDS): $(LIB_HDR) bindings/abi.py bindings/build_lib.py bindings/cdef.py $(VENV)/.stamp
	$(PY) bindings/abi.py fields $@

# The library's ABI (bindings/abi.py): every public struct has the same
# layout (sizeof, alignment, offset and size of each field) in the
# Cortex-M4F build (ARM_FLAGS, float) as in the x86-64 build of the float
# configuration; every exported function links from C++ (extern "C").
lib-abi: deps $(BUILD)/lib/libsvsdp_double.a
	$(PY) bindings/abi.py layout --out $(BUILD)/abi --host-cc "$(CC)" --host-flags="-DSVSDP_REAL_FLOAT" \
	  --arm-cc "$(ARM_CC)" --arm-flags="$(ARM_FLAGS)"
	$(PY) bindings/abi.py cxx --out $(BUILD)/abi --cxx "$(CXX)" --archive $(BUILD)/lib/libsvsdp_double.a

# Cortex-M4F build of the library (float, -Os) and its size: code size and
# stack frames per block (-fstack-usage, -fcallgraph-info: bench/target_sizes.py).
ARM_OBJS := $(patsubst lib/src/%.c,$(BUILD)/arm/%.o,$(LIB_SRC))
ARM_CALLGRAPHS := $(ARM_OBJS:.o=.ci)

# one compile writes the object, its .su and its .ci
$(BUILD)/arm/%.o $(BUILD)/arm/%.ci: lib/src/%.c $(LIB_HDR) $(LIB_SRC_HDR)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(LIB_WARN) $(ARM_FLAGS) -g -fstack-usage -fcallgraph-info=su -Ilib/include -c $< -o $(@D)/$*.o

$(BUILD)/arm/libsvsdp_m4f.a: $(ARM_OBJS)
	rm -f $@
	arm-none-eabi-ar rcs $@ $^

lib-arm: deps-apt $(BUILD)/arm/libsvsdp_m4f.a $(ARM_CALLGRAPHS)
	arm-none-eabi-size -t $(BUILD)/arm/libsvsdp_m4f.a
	python3 bench/target_sizes.py $(BUILD)/arm

# The library's C tests on a Cortex-M4F model: QEMU's mps2-an386 with
# semihosting (docs/target.md). The library objects are lib-arm's (float,
# ARM_FLAGS: the code that ships); each lib/tests/test_*.c is linked with
# the start-up code and a cmocka subset (lib/tests/target/) into one ELF.
TARGET_DIR := lib/tests/target
TARGET_BUILD := $(BUILD)/target
TARGET_ELFS := $(patsubst lib/tests/%.c,$(TARGET_BUILD)/%.elf,$(LIB_TESTS))
TARGET_CFLAGS := $(LIB_WARN) -Wno-conversion $(ARM_FLAGS) -g -Ilib/include -Ilib/tests -I$(dir $(LIB_FIELDS)) \
	-isystem $(TARGET_DIR)
TARGET_LDFLAGS := -T $(TARGET_DIR)/mps2-an386.ld --specs=rdimon.specs -nostartfiles -Wl,--gc-sections
TARGET_RUNTIME_OBJS := $(TARGET_BUILD)/obj/startup.o $(TARGET_BUILD)/obj/cmocka_target.o
TARGET_HDR := $(wildcard $(TARGET_DIR)/*.h) $(wildcard lib/tests/*.h)

$(TARGET_BUILD)/obj/%.o: $(TARGET_DIR)/%.c $(TARGET_HDR)
	@mkdir -p $(dir $@)
	$(ARM_CC) $(TARGET_CFLAGS) -c $< -o $@

$(TARGET_BUILD)/%.elf: lib/tests/%.c $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(TARGET_HDR) $(LIB_HDR) $(LIB_FIELDS) \
		$(TARGET_DIR)/mps2-an386.ld
	@mkdir -p $(dir $@)
	$(ARM_CC) $(TARGET_CFLAGS) $< $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(TARGET_LDFLAGS) -lm -o $@

test-target: deps-apt $(TARGET_ELFS)
	$(TARGET_DIR)/run $(TARGET_ELFS)

# The stack the controller's calls use on the target, libm included (bench/target_stack.c).
$(TARGET_BUILD)/target_stack.elf: bench/target_stack.c $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(TARGET_HDR) $(LIB_HDR) \
		$(TARGET_DIR)/mps2-an386.ld
	@mkdir -p $(dir $@)
	$(ARM_CC) $(TARGET_CFLAGS) $< $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(TARGET_LDFLAGS) -lm -o $@

bench-target: deps-apt $(TARGET_BUILD)/target_stack.elf
	$(TARGET_DIR)/run $(TARGET_BUILD)/target_stack.elf

# One test program from any source: make target-elf TARGET_SRC=x.c TARGET_ELF=x.elf
# (tests/test_target.py builds a failing one to see the runner fail).
target-elf: $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(LIB_FIELDS)
	$(ARM_CC) $(TARGET_CFLAGS) $(TARGET_SRC) $(TARGET_RUNTIME_OBJS) $(ARM_OBJS) $(TARGET_LDFLAGS) -lm -o $(TARGET_ELF)

$(GEN)/svsdp_dbc.c $(GEN)/svsdp_dbc.h: configs/svsdp.dbc $(VENV)/.stamp
	@mkdir -p $(GEN)
	$(VENV)/bin/cantools generate_c_source --database-name svsdp_dbc -o $(GEN) configs/svsdp.dbc

$(GEN)/svsdp.c $(GEN)/svsdp.h: configs/svsdp.idl
	@mkdir -p $(GEN)
	cd $(GEN) && idlc -l c $(abspath configs/svsdp.idl) 2>/dev/null

$(GEN)/%.o: $(GEN)/%.c $(GEN)/svsdp_dbc.h $(GEN)/svsdp.h
	$(CC) -std=c11 -O2 -fPIC -I$(GEN) -c $< -o $@

$(BUILD)/obj/runtime/%.o: runtime/src/%.c $(RUNTIME_HDR) $(LIB_HDR) $(HOSTED_HDR) $(GEN)/svsdp_dbc.h $(GEN)/svsdp.h
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -c $< -o $@

# C only: the plant is not linked (nm on the binary shows no svsdp_plant_*)
# the CANopen master core (--io canopen:...)
RUNTIME_CO_OBJ := $(patsubst runtime/canopen/src/%.c,$(BUILD)/obj/runtime-co/%.o,$(CO_SRC))
$(BUILD)/obj/runtime-co/%.o: runtime/canopen/src/%.c $(CO_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CO_CFLAGS) -c $< -o $@

$(RUNTIME_BIN): $(RUNTIME_OBJ) $(RUNTIME_CO_OBJ) $(GEN_OBJ) $(HOSTED_LIB) $(BUILD)/lib/libsvsdp_double.a
	@mkdir -p $(dir $@)
	$(CC) $^ -lddsc -lcyaml -lpthread -ldl -lm -o $@

$(BUILD)/obj/runtime/rt_io_sim.o: runtime/src/rt_io_sim.c $(RUNTIME_HDR) $(HOSTED_HDR) $(PLANT_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -Iharness/plant/include -c $< -o $@

$(IO_SIM_SO): $(BUILD)/obj/runtime/rt_io_sim.o $(PLANT_LIB) $(HOSTED_LIB)
	@mkdir -p $(dir $@)
	$(CXX) -shared $^ -lm -o $@

runtime: deps $(RUNTIME_BIN)

# Runtime test programs: C unit tests (cmocka) and the helpers the pytest
# suites start as processes.
RUNTIME_TEST_BINS := $(BUILD)/tests/test_spsc $(BUILD)/tests/test_spsc_tsan $(BUILD)/tests/test_slcan \
	$(BUILD)/tests/test_commands $(CO_TEST_BINS) $(BUILD)/tests/test_canopen_config $(BUILD)/tests/test_canopen_boot
RUNTIME_TEST_TOOLS := $(BUILD)/tests/dds_echo $(BUILD)/tests/slcan_loop $(BUILD)/tests/slcan_rig
CAN_SRC := runtime/src/rt_io_slcan.c runtime/src/rt_slcan.c runtime/src/rt_can_frames.c runtime/src/rt_socketcan.c

$(BUILD)/tests/test_slcan: runtime/tests/test_slcan.c $(CAN_SRC) $(GEN)/svsdp_dbc.c $(RUNTIME_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -O1 $(SANITIZE) runtime/tests/test_slcan.c $(CAN_SRC) $(GEN)/svsdp_dbc.c \
	  -lcmocka -lm -pthread -o $@

$(BUILD)/tests/test_commands: runtime/tests/test_commands.c runtime/src/rt_commands.c lib/src/supervisor.c \
		$(RUNTIME_HDR) $(LIB_HDR) $(LIB_SRC_HDR) $(GEN)/svsdp.h
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -O1 $(SANITIZE) runtime/tests/test_commands.c runtime/src/rt_commands.c \
	  lib/src/supervisor.c -lcmocka -lm -o $@

$(BUILD)/tests/test_canopen_config: runtime/tests/test_canopen_config.c runtime/src/rt_canopen_config.c $(CO_SRC) \
		$(RUNTIME_HDR) $(CO_HDR) $(HOSTED_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -O1 $(SANITIZE) runtime/tests/test_canopen_config.c runtime/src/rt_canopen_config.c \
	  $(CO_SRC) $(HOSTED_LIB) -lcyaml -lcmocka -lm -o $@

$(BUILD)/tests/test_canopen_boot: runtime/tests/test_canopen_boot.c runtime/src/rt_canopen_boot.c $(CO_SRC) \
		$(RUNTIME_HDR) $(CO_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -O1 $(SANITIZE) runtime/tests/test_canopen_boot.c runtime/src/rt_canopen_boot.c \
	  $(CO_SRC) -lcmocka -lm -o $@

$(BUILD)/tests/test_co_%: runtime/tests/test_co_%.c $(CO_SRC) $(CO_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(CO_CFLAGS) -Wno-conversion -O1 $(SANITIZE) $< $(CO_SRC) -lcmocka -o $@

$(CO_TEST_SO): $(CO_SRC) $(CO_HDR) runtime/tests/co_test_sizes.c
	@mkdir -p $(dir $@)
	$(CC) $(CO_CFLAGS) -shared $(CO_SRC) runtime/tests/co_test_sizes.c -o $@

$(BUILD)/tests/slcan_loop: runtime/tests/slcan_loop.c $(CAN_SRC) $(GEN)/svsdp_dbc.c $(RUNTIME_HDR)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) runtime/tests/slcan_loop.c $(CAN_SRC) $(GEN)/svsdp_dbc.c -lm -pthread -o $@

# The deterministic rig of the SLCAN end-to-end tests: plant + DBC frames on a pty.
$(BUILD)/tests/slcan_rig: runtime/tests/slcan_rig.c $(BUILD)/obj/runtime/rt_slcan.o $(BUILD)/obj/runtime/rt_config.o \
		$(GEN)/svsdp_dbc.o $(RUNTIME_HDR) $(HOSTED_LIB) $(BUILD)/lib/libsvsdp_double.a $(PLANT_LIB)
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -Iharness/plant/include -c runtime/tests/slcan_rig.c -o $(BUILD)/obj/slcan_rig.o
	$(CXX) $(BUILD)/obj/slcan_rig.o $(BUILD)/obj/runtime/rt_slcan.o $(BUILD)/obj/runtime/rt_config.o \
	  $(GEN)/svsdp_dbc.o $(PLANT_LIB) $(HOSTED_LIB) $(BUILD)/lib/libsvsdp_double.a -lcyaml -lutil -lm -o $@

$(BUILD)/tests/test_spsc: runtime/tests/test_spsc.c runtime/src/rt_spsc.h
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) $< -lcmocka -lpthread -o $@

$(BUILD)/tests/test_spsc_tsan: runtime/tests/test_spsc.c runtime/src/rt_spsc.h
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) -O1 -fsanitize=thread $< -lcmocka -lpthread -o $@

$(BUILD)/tests/dds_echo: runtime/tests/dds_echo.c $(BUILD)/obj/runtime/rt_dds.o $(GEN)/svsdp.o
	@mkdir -p $(dir $@)
	$(CC) $(RUNTIME_CFLAGS) $^ -lddsc -lpthread -o $@

runtime-test: $(RUNTIME_TEST_BINS)
	@set -e; for t in $(RUNTIME_TEST_BINS); do echo "== $$t"; $$t; done

# libFuzzer targets (clang): the SLCAN parser, stream assembly and CAN
# frame decoding; the command and setpoint checks; the configuration loader;
# the --set override parser; the CANopen master core's frame parsers
# (SDO client, heartbeat, EMCY, PDO unpack, CiA 402).
# `make fuzz` runs each FUZZ_SECONDS, `make test` FUZZ_SMOKE_SECONDS; the
# corpora grow in build/fuzz/corpus/ from runtime/fuzz/seeds/ (and the
# project's configs for the loader); crashes land in build/fuzz/crashes/.
FUZZ_TARGETS := slcan commands config overrides canopen canopen_config
FUZZ_SECONDS ?= 60
FUZZ_SMOKE_SECONDS ?= 3
FUZZ_FLAGS := -std=c11 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined \
	-D_GNU_SOURCE -Iruntime/src -Ilib/include -Ihosted/include -I$(GEN)
FUZZ_BINS := $(foreach t,$(FUZZ_TARGETS),$(BUILD)/fuzz/fuzz_$(t))

$(BUILD)/fuzz/fuzz_slcan: runtime/fuzz/fuzz_slcan.c runtime/src/rt_slcan.c runtime/src/rt_can_frames.c \
		$(GEN)/svsdp_dbc.c $(RUNTIME_HDR) | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) $(filter %.c,$^) -lm -o $@

$(BUILD)/fuzz/fuzz_commands: runtime/fuzz/fuzz_commands.c runtime/src/rt_commands.c lib/src/supervisor.c \
		$(RUNTIME_HDR) $(LIB_HDR) $(LIB_SRC_HDR) $(GEN)/svsdp.h | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) $(filter %.c,$^) -lm -o $@

$(BUILD)/fuzz/fuzz_config: runtime/fuzz/fuzz_config.c runtime/src/rt_config.c $(HOSTED_SRC) $(LIB_SRC) \
		$(RUNTIME_HDR) $(HOSTED_HDR) $(LIB_HDR) | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) $(filter %.c,$^) -lcyaml -lm -o $@

$(BUILD)/fuzz/fuzz_overrides: runtime/fuzz/fuzz_overrides.c $(HOSTED_SRC) $(LIB_SRC) $(HOSTED_HDR) $(LIB_HDR) $(LIB_SRC_HDR) | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) $(filter %.c,$^) -lcyaml -lm -o $@

$(BUILD)/fuzz/fuzz_canopen: runtime/fuzz/fuzz_canopen.c $(CO_SRC) $(CO_HDR) | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) -Iruntime/canopen/include $(filter %.c,$^) -o $@

$(BUILD)/fuzz/fuzz_canopen_config: runtime/fuzz/fuzz_canopen_config.c runtime/src/rt_canopen_config.c $(HOSTED_SRC) \
		$(LIB_SRC) $(CO_SRC) $(RUNTIME_HDR) $(HOSTED_HDR) $(CO_HDR) | deps-apt
	@mkdir -p $(dir $@)
	clang $(FUZZ_FLAGS) -Iruntime/canopen/include $(filter %.c,$^) -lcyaml -lm -o $@

# the corpora: the seeds, and the configs with their selector byte (fuzz_config.c, fuzz_canopen_config.c)
FUZZ_CONFIG_SEEDS := runtime plant controller scenarios/fig9-tracking
$(BUILD)/fuzz/.corpus: $(wildcard runtime/fuzz/seeds/*/*) $(foreach f,$(FUZZ_CONFIG_SEEDS),configs/$(f).yaml) \
		configs/canopen.yaml tests/data/canopen-emulators.yaml
	@for t in $(FUZZ_TARGETS); do mkdir -p $(BUILD)/fuzz/corpus/$$t; done
	@for t in slcan commands overrides canopen; do cp runtime/fuzz/seeds/$$t/* $(BUILD)/fuzz/corpus/$$t/; done
	@i=0; for f in $(FUZZ_CONFIG_SEEDS); do \
	  { printf "\\$$(printf '%03o' $$i)"; cat configs/$$f.yaml; } > $(BUILD)/fuzz/corpus/config/seed-$$(basename $$f).yaml; \
	  i=$$((i + 1)); done
	@for f in configs/canopen.yaml tests/data/canopen-emulators.yaml; do \
	  { printf '\000'; cat $$f; } > $(BUILD)/fuzz/corpus/canopen_config/seed-$$(basename $$f); done
	@touch $@

fuzz: all $(FUZZ_BINS) $(BUILD)/fuzz/.corpus
	@set -e; for t in $(FUZZ_TARGETS); do runtime/fuzz/run $(BUILD) $$t $(FUZZ_SECONDS); done

fuzz-smoke: $(FUZZ_BINS) $(BUILD)/fuzz/.corpus $(BUILD)/gen/svsdp_dbc.h
	@set -e; for t in $(FUZZ_TARGETS); do runtime/fuzz/run $(BUILD) $$t $(FUZZ_SMOKE_SECONDS); done

test: all lib-test lib-abi runtime-test $(RUNTIME_TEST_TOOLS) fuzz-smoke
	@if command -v qemu-system-arm >/dev/null; then $(MAKE) test-target; \
	else echo "test-target skipped: no qemu-system-arm"; fi
	$(VENV)/bin/pytest

# The main job: the cyclic runtime in real time with the simulated plant on
# the paper's fig. 9 program (configs/runtime.yaml).
run: all
	@mkdir -p $(BUILD)/run
	$(RUNTIME_BIN) --config configs/runtime.yaml --io sim --summary $(BUILD)/run/runtime-summary.json

# The robustness acceptance sweep (docs/sweep.md): the fig. 9 program from
# tank pressure (fig9-load-push, its 24 s leave room to pressurize under
# load) on 1000 plants and static loads drawn from configs/spreads/machines.yaml
# (the spread replaces the scenario's load), on a local Dask cluster; the
# table, summary and figures in build/sweep/fig9-load-1/.
SWEEP_SAMPLES ?= 1000
sweep: all
	$(VENV)/bin/svsdp sweep fig9-load-push --samples $(SWEEP_SAMPLES) --seed 1 --out $(BUILD)/sweep/fig9-load-1

$(BUILD)/bench/controller_replay: bench/controller_replay.c $(BUILD)/lib/libsvsdp_double.a
	@mkdir -p $(dir $@)
	$(CC) -std=c99 -O2 -Wall -Wextra -Werror -Ilib/include $< $(BUILD)/lib/libsvsdp_double.a -lm -o $@

bench: all $(BUILD)/bench/controller_replay lib-arm $(BUILD)/tests/slcan_rig
	@if command -v qemu-system-arm >/dev/null; then $(MAKE) bench-target; \
	else echo "bench-target skipped: no qemu-system-arm"; fi
	$(PY) bench/bench_plant.py
	$(PY) bench/bench_closed_loop.py
	$(PY) bench/bench_controller.py
	$(PY) bench/bench_runtime.py
	$(PY) bench/bench_faults.py

clean:
	rm -rf $(BUILD) harness/svsdp/_lib_*.so harness/svsdp/__pycache__ harness/svsdp/*/__pycache__ \
	  tests/__pycache__
