# The one entry point: make | make test | make run | make bench | make clean.
# Every target does its own set-up first (Debian packages, .venv).

SHELL := /bin/bash
BUILD := build
VENV := .venv
PY := $(VENV)/bin/python
APT_PACKAGES := g++ make libeigen3-dev python3-dev python3-venv

CXX ?= g++
CXXFLAGS_PLANT := -std=c++17 -O2 -fno-math-errno -fPIC -Wall -Wextra -Werror -pedantic \
	-Iharness/plant/include -isystem /usr/include/eigen3
PLANT_SRC := $(wildcard harness/plant/src/*.cpp)
PLANT_HDR := harness/plant/include/svsdp_plant.h $(wildcard harness/plant/src/*.hpp)
PLANT_OBJ := $(patsubst harness/plant/src/%.cpp,$(BUILD)/obj/plant/%.o,$(PLANT_SRC))
PLANT_LIB := $(BUILD)/lib/libsvsdp_plant.a
PLANT_EXT_STAMP := $(BUILD)/.plant-cffi

.PHONY: all deps deps-apt deps-venv test run bench clean

all: deps $(PLANT_EXT_STAMP)

deps: deps-apt deps-venv

# Install the Debian packages that are missing (sudo when not root).
deps-apt:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  sudo=""; [ "$$(id -u)" -eq 0 ] || sudo=sudo; \
	  echo "deps: installing$$missing"; \
	  $$sudo apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq $$missing; \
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

$(PLANT_LIB): $(PLANT_OBJ)
	@mkdir -p $(dir $@)
	ar rcs $@ $^

$(PLANT_EXT_STAMP): $(PLANT_LIB) bindings/build_plant.py bindings/cdef.py $(VENV)/.stamp
	$(PY) bindings/build_plant.py $(PLANT_LIB) $(BUILD)/cffi
	cp $(BUILD)/cffi/svsdp/_plant_cffi*.so harness/svsdp/
	@touch $@

test: all
	$(VENV)/bin/pytest

run: all
	@mkdir -p $(BUILD)/run
	$(VENV)/bin/svsdp simulate fig3-open-loop --summary $(BUILD)/run/fig3-summary.json \
	  --plot $(BUILD)/run/fig3.png --mcap $(BUILD)/run/fig3.mcap

bench: all
	$(PY) bench/bench_plant.py

clean:
	rm -rf $(BUILD) harness/svsdp/_plant_cffi*.so harness/svsdp/__pycache__ tests/__pycache__
