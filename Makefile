# Thin wrapper over the CMake presets (CMakePresets.json). Every target first installs the
# Debian packages it needs and lacks (as root, or through sudo).

SHELL := /bin/bash
# What configuring the host preset and building psocal-sim need (make sim installs these only).
SIM_PACKAGES := cmake ninja-build g++ pkg-config python3 \
	libeigen3-dev libgtest-dev libgmock-dev libbenchmark-dev \
	libcli11-dev nlohmann-json3-dev libmbedtls-dev libgpiod-dev
PACKAGES := $(SIM_PACKAGES) gnuplot-nox libceres-dev \
	gcc-arm-none-eabi binutils-arm-none-eabi libnewlib-arm-none-eabi \
	libstdc++-arm-none-eabi-newlib
# The lint tests of the host preset and make format (docs/development.md).
PACKAGES += clang-format-14 clang-tidy-14
# The Linux board (hal/socketcan, hal/gpiod, psocald) and its real-kernel rig (tests/rig):
# libgpiod, CAN tools, and User-Mode Linux with busybox's insmod for the CAN modules.
PACKAGES += libgpiod-dev gpiod can-utils iproute2 user-mode-linux busybox-static jq
# The rig's GPIO half (tests/rig/gpio-run.sh): Debian's kernel under qemu, with gpio-sim built
# out of tree from the matching source and headers (make, gcc: the kernel's module build).
PACKAGES += qemu-system-x86 linux-image-amd64 linux-headers-amd64 linux-source-6.1 \
	cpio xz-utils make gcc
# The Cortex-M4 image under emulation, and the ARM Linux cross builds (Debian multiarch: the
# target's libraries as <package>:<arch>; header-only packages serve every architecture).
CROSS_ARCHS := arm64 armhf
CROSS_LIBS := libgtest-dev libgmock-dev libbenchmark-dev libmbedtls-dev libgpiod-dev
# The unit image: mbedTLS's Debian source, unpacked by `apt-get source` (dpkg-source, from
# dpkg-dev); its rig (tests/rig/mcu-scenarios.sh) uses qemu-system-arm, can-utils' slcand and
# the UML kernel's slcan.ko, all listed already.
PACKAGES += dpkg-dev
PACKAGES += qemu-system-arm qemu-user python3 \
	g++-aarch64-linux-gnu g++-arm-linux-gnueabihf \
	$(foreach a,$(CROSS_ARCHS),$(addsuffix :$(a),$(CROSS_LIBS)))

# The fuzz preset (tests/fuzz): Debian's clang with libFuzzer (in libclang-rt-14-dev).
PACKAGES += clang-14 libclang-rt-14-dev
# How long `make fuzz` runs each target, seconds.
FUZZ_SECONDS ?= 600

# Installs those of the Debian packages $(1) that are missing (as root, or through sudo).
define install-missing
@missing=$$(for p in $(1); do \
    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q 'install ok installed' || echo $$p; \
  done); \
if [ -n "$$missing" ]; then \
  echo "installing:" $$missing; \
  if [ "$$(id -u)" -eq 0 ]; then sudo=; else sudo=sudo; fi; \
  $$sudo apt-get update -qq && \
  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends $$missing; \
fi
endef

.PHONY: all deps sim-deps build sim test rig-long bench size footprint figures fuzz format clean

all: build

deps:
	@for a in $(CROSS_ARCHS); do \
	  dpkg --print-foreign-architectures | grep -qx $$a && continue; \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=; else sudo=sudo; fi; \
	  echo "adding architecture $$a"; $$sudo dpkg --add-architecture $$a; \
	done
	$(call install-missing,$(PACKAGES))
	@# Node.js runs the independent DBC decoder (candied, pinned in package-lock.json).
	@if ! command -v node >/dev/null || ! command -v npm >/dev/null; then \
	  if [ "$$(id -u)" -eq 0 ]; then sudo=; else sudo=sudo; fi; \
	  $$sudo apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $$sudo apt-get install -y -qq --no-install-recommends nodejs npm; \
	fi
	@if [ ! -d tests/protocol/dbc-check/node_modules/candied ]; then \
	  npm ci --prefix tests/protocol/dbc-check --no-audit --no-fund --loglevel=error; \
	fi

build: deps
	cmake --preset host
	cmake --build --preset host

sim-deps:
	$(call install-missing,$(SIM_PACKAGES))

# Only what psocal-sim needs: its packages (no emulators, cross toolchains or kernels) and its
# target (not the tests and benchmarks). The lint tests are left unregistered: they need
# packages make sim does not install.
sim: sim-deps
	cmake --preset host -DPSOCAL_LINT=OFF
	cmake --build --preset host --target psocal-sim
	./build/host/bin/psocal-sim table2

test: deps
	cmake --workflow --preset host
	cmake --workflow --preset sanitize
	cmake --workflow --preset cortex-m4f
	cmake --build --preset cortex-m4f --target size
	cmake --workflow --preset aarch64
	cmake --workflow --preset armhf

# The rig's long scenarios (label "long", left out of `make test`): sixteen units on one vcan.
rig-long: build
	ctest --test-dir build/host -L long --output-on-failure

bench: build
	./build/host/bin/psocal-bench

size: deps
	cmake --workflow --preset cortex-m4f
	cmake --build --preset cortex-m4f --target size

# docs/footprint.md: the Cortex-M4F image's flash, RAM, stack and instruction counts, with its
# float result against the host's double reference.
footprint: deps
	cmake --preset host
	cmake --build --preset host --target psocal-mcu-reference psocal-frontend-log
	cmake --preset cortex-m4f -DPSOCAL_MCU_REFERENCE=$(CURDIR)/build/host/bin/psocal-mcu-reference \
	  -DPSOCAL_FRONTEND_LOG=$(CURDIR)/build/host/bin/psocal-frontend-log
	cmake --build --preset cortex-m4f --target footprint

# The figures in docs/figures/, rendered by gnuplot from psocal-sim runs.
figures: build
	mkdir -p build/figures docs/figures
	./build/host/bin/psocal-sim calibrate ../shared/data/xsens_acc.mat --kind adc --scale 4000 --zero-g 32768 --plot build/figures/xsens > /dev/null
	./build/host/bin/psocal-sim stream --out build/figures/sim.txt --pose-error-deg 2 --drop 0.002 --seed 4
	./build/host/bin/psocal-sim calibrate build/figures/sim.txt --plot build/figures/sim > /dev/null
	./build/host/bin/psocal-sim table2 --noise 10 --quantise --repeat 1 --plot build/figures/table2 > /dev/null
	./build/host/bin/psocal-sim montecarlo --trials 2000 --plot build/figures/montecarlo > /dev/null
	./build/host/bin/psocal-sim chamber --plot build/figures/chamber > /dev/null
	./build/host/bin/psocal-sim chamber --in-use --plot build/figures/in_use > /dev/null
	./build/host/bin/psocal-sim calibrate ../shared/data/xsens_acc.mat --kind adc --scale 4000 --zero-g 32768 --analyse --plot build/figures/xsens_analyse > /dev/null
	cp build/figures/xsens/acquisition.png docs/figures/acquisition_xsens.png
	cp build/figures/sim/acquisition.png docs/figures/acquisition_simulated.png
	cp build/figures/table2/table2_cost.png docs/figures/table2_cost.png
	cp build/figures/montecarlo/montecarlo_errors.png docs/figures/montecarlo_errors.png
	cp build/figures/chamber/chamber_error.png docs/figures/chamber_error.png
	cp build/figures/in_use/in_use_error.png docs/figures/in_use_error.png
	cp build/figures/xsens_analyse/recording_residuals.png docs/figures/recording_residuals_xsens.png

# Long fuzz runs (docs/reliability.md): every target for FUZZ_SECONDS at nice 19.
fuzz: deps
	cmake --preset fuzz
	cmake --build --preset fuzz
	tests/fuzz/run.sh build/fuzz $(FUZZ_SECONDS)

# Rewrites the project's sources with clang-format-14 and .clang-format; the file list is
# cmake/lint/format.cmake's, which the lint.format test checks.
format: deps
	cmake -DMODE=fix -P cmake/lint/format.cmake

clean:
	rm -rf build
