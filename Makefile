# headbooth — the two commands a newcomer needs are `make demo` and `make test` (README.md).
# Both install missing Debian packages (as root) and build first.
BUILD ?= build
JOBS ?= $(shell nproc)
CMAKE_FLAGS ?=
FUZZ_SECONDS ?= 60

# ccache: hash paths relative to the checkout, so any clone of the project (CI's included)
# reuses objects compiled in another clone on the same machine.
export CCACHE_BASEDIR := $(CURDIR)
export CCACHE_NOHASHDIR := 1

.PHONY: all deps build test test-fast analyse asan fuzz bench demo format clean deb deb-install-test deb-arm64 arm64-test

all: build

deps:
	@scripts/install-deps

# Configure only once; later builds let CMake decide whether it needs to re-run itself.
$(BUILD)/CMakeCache.txt:
	cmake -S . -B $(BUILD) -G Ninja $(CMAKE_FLAGS)

build: deps $(BUILD)/CMakeCache.txt
	cmake --build $(BUILD) -j $(JOBS)

# Everything CI proves: a build with warnings as errors (HEADBOOTH_WERROR, also the default),
# the full suite, the static analysis, the sanitizer pass, the bounded fuzz run and the package
# check (make deb: file list, Depends and lintian as docs/package.md says).
test: deps $(BUILD)/CMakeCache.txt
	@grep -q '^HEADBOOTH_WERROR:BOOL=ON$$' $(BUILD)/CMakeCache.txt || cmake -S . -B $(BUILD) -DHEADBOOTH_WERROR=ON
	cmake --build $(BUILD) -j $(JOBS)
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS) --timeout 900
	scripts/run-static-analysis $(BUILD) $(JOBS)
	$(MAKE) --no-print-directory asan
	$(MAKE) --no-print-directory fuzz
	$(MAKE) --no-print-directory deb

# Just the main suite (no sanitizer or fuzz pass), for quick local iterations.
test-fast: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# cppcheck over the project's own sources (scripts/run-static-analysis; suppressions with their
# reasons in scripts/cppcheck-suppressions.txt).
analyse: deps $(BUILD)/CMakeCache.txt
	scripts/run-static-analysis $(BUILD) $(JOBS)

# AddressSanitizer + UndefinedBehaviorSanitizer build running the unit tests. -O1 (asserts kept):
# at -O0 the generated head template alone takes minutes per test process under ASan.
asan: deps
	@[ -f build-asan/CMakeCache.txt ] || cmake -S . -B build-asan -G Ninja \
	    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g" \
	    -DHEADBOOTH_SANITIZE=ON -DHEADBOOTH_BUILD_BENCH=OFF
	cmake --build build-asan -j $(JOBS)
	cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
	    ctest --output-on-failure -j $(JOBS) -L unit

# libFuzzer targets (clang), each for FUZZ_SECONDS, corpora in tests/fuzz/corpus/<target>/.
fuzz: deps
	@[ -f build-fuzz/CMakeCache.txt ] || CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja \
	    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DHEADBOOTH_FUZZ=ON -DHEADBOOTH_BUILD_TESTS=OFF \
	    -DHEADBOOTH_BUILD_BENCH=OFF
	cmake --build build-fuzz -j $(JOBS) --target fuzz_all
	scripts/run-fuzzers build-fuzz $(FUZZ_SECONDS)

bench: build
	scripts/run-benchmarks $(BUILD) $(BENCH_FILTER)

# The README's first command: a synthetic sample pair (seed 1, generated once) through the whole
# pipeline with a headless turntable preview; the .glb is checked with the Khronos validator.
DEMO ?= $(BUILD)/demo
demo: build
	@[ -f $(DEMO)/sample/fixture.json ] || $(BUILD)/bin/headbooth fixtures synth --seed 1 --out $(DEMO)/sample
	$(BUILD)/bin/headbooth process --fixture $(DEMO)/sample --out $(DEMO)/out --formats glb,dae,obj --preview
	@node tools/gltf-validate.mjs $(DEMO)/out/head.glb >/dev/null && echo "glTF validator: $(DEMO)/out/head.glb has no errors"
	@echo
	@echo "Inputs:  $(DEMO)/sample/front.png, $(DEMO)/sample/profile.png"
	@echo "Outputs: $(DEMO)/out/ (head.glb, head.dae, head.obj, texture.png, normal.png, report.json)"
	@echo "Open the head in any glTF 2.0 viewer (e.g. Blender: File > Import > glTF 2.0, or a web glTF viewer)"
	@echo "  or run: $(BUILD)/bin/headbooth render --model $(DEMO)/out/head.glb --out $(DEMO)/render --contact-sheet"
	@echo "Turntable contact sheet: $(DEMO)/out/preview.png (e.g. xdg-open $(DEMO)/out/preview.png)"
	@echo "Report (timings, metrics): $(DEMO)/out/report.json; score it: $(BUILD)/bin/headbooth eval --fixture $(DEMO)/sample --result $(DEMO)/out"

# The Debian package (docs/package.md): its own build tree, configured for /usr, without tests.
# DEB_RELEASE sets the Debian revision (an upgrade test builds the same tree as N and N+1).
DEB_BUILD ?= build-deb
DEB_RELEASE ?= 1
deb: deps
	cmake -S . -B $(DEB_BUILD) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr \
	    -DHEADBOOTH_BUILD_TESTS=OFF -DHEADBOOTH_BUILD_BENCH=OFF -DHEADBOOTH_DEB_RELEASE=$(DEB_RELEASE) >/dev/null
	cmake --build $(DEB_BUILD) -j $(JOBS)
	rm -f $(DEB_BUILD)/package/headbooth_*.deb
	cd $(DEB_BUILD) && cpack -G DEB >/dev/null
	scripts/deb-check --lintian $(DEB_BUILD)/package/headbooth_*.deb

# The install test: revision 1 and revision 2 of the same tree in a fresh Debian 12 root
# (scripts/deb-install-test; install, run, upgrade, roll back, remove, purge). Not in make test.
deb-install-test:
	$(MAKE) --no-print-directory deb DEB_RELEASE=2
	cp $(DEB_BUILD)/package/headbooth_*-2_*.deb $(DEB_BUILD)/
	$(MAKE) --no-print-directory deb DEB_RELEASE=1
	scripts/deb-install-test $(DEB_BUILD)/package/headbooth_*-1_*.deb $(DEB_BUILD)/headbooth_*-2_*.deb

# arm64 (docs/package.md#arm64): cross-compiled with Debian's g++-aarch64-linux-gnu against an
# arm64 root holding the -dev packages (scripts/cross-root, built once), packaged like amd64.
# arm64-test also builds the unit tests and runs them, and the demo pair, under qemu-user.
# One compile job when the machine is loaded (load average above 4), else JOBS.
ARM64_ROOT ?= /var/tmp/headbooth-arm64-root
ARM64_BUILD ?= build-arm64
ARM64_JOBS ?= $(shell awk -v j=$(JOBS) '{print ($$1 > 4) ? 1 : j}' /proc/loadavg)
ARM64_UNIT_TESTS = test_booth test_capture test_config test_config_hash test_core test_detect_unit \
    test_export test_model test_synth test_texture
deb-arm64:
	scripts/cross-root arm64 $(ARM64_ROOT)
	@[ -f $(ARM64_BUILD)/CMakeCache.txt ] || cmake -S . -B $(ARM64_BUILD) -G Ninja \
	    -DCMAKE_TOOLCHAIN_FILE=$(CURDIR)/cmake/toolchain-arm64.cmake -DHEADBOOTH_SYSROOT=$(ARM64_ROOT) \
	    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_INSTALL_PREFIX=/usr -DHEADBOOTH_BUILD_BENCH=OFF \
	    -DCMAKE_SKIP_INSTALL_ALL_DEPENDENCY=ON -DHEADBOOTH_DEB_RELEASE=$(DEB_RELEASE) >/dev/null
	cmake --build $(ARM64_BUILD) -j $(ARM64_JOBS) --target headbooth headboothd headbooth_deb_changelog
	scripts/cross-shlibdeps $(ARM64_ROOT) $(ARM64_BUILD)/packaging/shlibdeps.txt \
	    $(ARM64_BUILD)/bin/headbooth $(ARM64_BUILD)/bin/headboothd
	rm -f $(ARM64_BUILD)/package/headbooth_*.deb
	cd $(ARM64_BUILD) && cpack -G DEB >/dev/null
	scripts/deb-check --lintian $(ARM64_BUILD)/package/headbooth_*_arm64.deb

arm64-test: deb-arm64 build
	cmake --build $(ARM64_BUILD) -j $(ARM64_JOBS) --target $(ARM64_UNIT_TESTS)
	scripts/arm64-test $(ARM64_ROOT) $(ARM64_BUILD) $(BUILD)

format:
	git ls-files '*.cpp' '*.h' | xargs clang-format -i

clean:
	rm -rf $(BUILD) build-asan build-fuzz
