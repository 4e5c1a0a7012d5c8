# glint: the front door. `make demo` and `make test` on a fresh Debian 12
# install what is missing (apt-get, as root or via sudo), build and run.
#
#   make deps       install missing Debian packages (idempotent, quiet if none)
#   make build      deps + configure and build the host preset (build/host)
#   make demo       build, then run `glint demo`
#   make test       host and host-asan builds + ctest, avr build, AVR budgets
#   make bench      build, then bench/run-bench.sh build/host
#   make bench-avr  avr build, then firmware/bench-avr.sh build/avr build/host
#   make clean      remove build/

# Everything a fresh machine needs for every target (g++ and cmake included).
DEB_PACKAGES := \
  cmake g++ pkg-config \
  gcc-avr avr-libc binutils-avr simavr libsimavr-dev libelf-dev \
  libgtest-dev libgmock-dev libbenchmark-dev librapidcheck-dev \
  libcli11-dev nlohmann-json3-dev libtomlplusplus-dev libfmt-dev libtbb-dev \
  gnuplot-nox python3-numpy python3-scipy

MAKEFLAGS += --no-print-directory

BUILD := build
GLINT := $(BUILD)/host/app/glint

# Targets share the build trees: never run them side by side (make -j).
.NOTPARALLEL:
.PHONY: all deps build build-host build-asan build-avr demo test test-host test-asan \
        bench bench-avr clean

all: build

deps:
	@missing=""; \
	for p in $(DEB_PACKAGES); do \
	  s=$$(dpkg-query -W -f='$${db:Status-Status}' "$$p" 2>/dev/null || true); \
	  [ "$$s" = installed ] || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then sudo=""; \
	  elif command -v sudo >/dev/null 2>&1; then sudo="sudo"; \
	  else echo "make deps: missing Debian packages:$$missing; run as root or install sudo" >&2; exit 1; fi; \
	  echo "make deps: installing$$missing"; \
	  $$sudo apt-get update -qq && \
	  $$sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

build: deps build-host

build-host:
	cmake --preset host
	cmake --build --preset host

build-asan:
	cmake --preset host-asan
	cmake --build --preset host-asan

build-avr:
	@test -f cmake/avr-toolchain.cmake || { \
	  echo "make: cmake/avr-toolchain.cmake does not exist yet (firmware/ work in progress)" >&2; exit 1; }
	cmake --preset avr
	cmake --build --preset avr

demo: build
	$(GLINT) demo
	@echo; $(GLINT) experiment calibration
	@echo; $(GLINT) experiment move180
	@echo; $(GLINT) experiment rotate90
	@echo; $(GLINT) experiment drift --plot $(BUILD)/glint-drift

test-host: build-host
	ctest --preset host

test-asan: build-asan
	ctest --preset host-asan

# The AVR measurement runs in `make test` with its budgets reported, not
# enforced, while the core is still over them (see README, "Status"): the
# image must still build, run in simavr and agree with the host build.
# `make bench-avr` enforces the budgets.
test: deps test-host test-asan build-avr
	bash firmware/bench-avr.sh --budgets report $(BUILD)/avr $(BUILD)/host

bench: build
	@test -f bench/run-bench.sh || { \
	  echo "make bench: bench/run-bench.sh does not exist yet (bench/ work in progress)" >&2; exit 1; }
	bash bench/run-bench.sh $(BUILD)/host

bench-avr: deps build-host build-avr
	@test -f firmware/bench-avr.sh || { \
	  echo "make bench-avr: firmware/bench-avr.sh does not exist yet (firmware/ work in progress)" >&2; exit 1; }
	bash firmware/bench-avr.sh $(BUILD)/avr $(BUILD)/host

clean:
	rm -rf $(BUILD)
