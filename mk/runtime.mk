# mk/runtime.mk — runtime/ (the shipped C) and its C tests in tests/c/: the library under the
# strict flags (mk/flags.mk) with gcc, clang and arm-none-eabi-gcc, the C tests (host,
# ASan+UBSan, valgrind), the golden vectors against `vtolgen eval --backend c`, the closed-loop
# demo, the CMake build. The Cortex-M4F run on QEMU is mk/m4f.mk. Included by the Makefile.
#
#   make runtime           the library (static archives) for every compiler and precision
#   make runtime-test      all the runtime checks below and the QEMU run (also in `make test`)
#   make runtime-demo      the pure-C closed loop (prints the position error shrinking)

RT_DIR := build/runtime
RT_STRICT := $(VTOLGEN_STRICT_FLAGS)
RT_LIB_SRC := $(sort $(wildcard runtime/*.c) $(wildcard generated/*.c))
RT_HDRS := $(wildcard runtime/*.h generated/*.h)
RT_TEST_SRC := tests/c/test_io.c
RT_INC := -Igenerated -Iruntime -Itests/c -I$(RT_DIR)
ARM_CC := arm-none-eabi-gcc
ARM_CPU := $(VTOLGEN_M4F_FLAGS)
RT_PRECISIONS := double float
rt_prec_flag = $(if $(filter float,$(1)),-DVTOLGEN_FLOAT,)

.PHONY: runtime runtime-test runtime-lib runtime-ctest runtime-asan runtime-valgrind \
        runtime-golden runtime-demo runtime-cmake

# runtime-qemu is defined in mk/m4f.mk (the Makefile includes it after this file)
RT_TEST_STEPS := runtime-lib runtime-ctest runtime-golden runtime-asan runtime-valgrind \
                 runtime-demo runtime-cmake runtime-qemu
TEST_STEPS += $(RT_TEST_STEPS)

runtime: runtime-lib
runtime-test: $(RT_TEST_STEPS)

# --- headers the tests include, computed at test time (never committed) ------------------
$(RT_DIR)/vtolgen_test_params.h: configs/default.toml tests/c/gen_vectors.py vtolgen/commands/export.py vtolgen/export.py $(STAMP)
	@mkdir -p $(RT_DIR)
	$(PY) tests/c/gen_vectors.py params $@ --config configs/default.toml
$(RT_DIR)/golden_vectors.h: configs/default.toml tests/c/gen_vectors.py vtolgen/export.py vtolgen/validation.py $(RT_LIB_SRC) $(RT_HDRS) $(STAMP)
	@mkdir -p $(RT_DIR)
	$(PY) tests/c/gen_vectors.py golden $@ --config configs/default.toml
RT_GEN_HDRS := $(RT_DIR)/vtolgen_test_params.h $(RT_DIR)/golden_vectors.h

# --- the library: every compiler x precision, strict flags, objects + static archive ------
# (arm: both precisions build; the float objects are the ones a Cortex-M4F links)
runtime-lib: $(DEPS_STAMP)
	@set -e; for cc in gcc clang $(ARM_CC); do for prec in $(RT_PRECISIONS); do \
	  out=$(RT_DIR)/lib/$$cc-$$prec; mkdir -p $$out; rm -f $$out/*.o; \
	  flags="$(RT_STRICT) -O2"; [ $$prec = double ] || flags="$$flags -DVTOLGEN_FLOAT"; \
	  [ $$cc != $(ARM_CC) ] || flags="$$flags $(ARM_CPU)"; \
	  for src in $(RT_LIB_SRC); do $$cc $$flags -Igenerated -Iruntime -c $$src -o $$out/$$(basename $$src .c).o; done; \
	  ar=ar; [ $$cc != $(ARM_CC) ] || ar=arm-none-eabi-ar; rm -f $$out/libvtolgen_runtime.a; \
	  $$ar rcs $$out/libvtolgen_runtime.a $$out/*.o; \
	  echo "runtime-lib: $$cc $$prec: $$(ls $$out/*.o | wc -l) objects, strict flags, -Werror: ok"; \
	done; done

# --- C tests on the host: double and float -------------------------------------------------
$(RT_DIR)/test_runtime-%: $(RT_LIB_SRC) $(RT_HDRS) $(RT_TEST_SRC) tests/c/test_runtime.c $(RT_GEN_HDRS)
	gcc $(RT_STRICT) -O2 $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_runtime.c -lm -o $@
$(RT_DIR)/golden-%: $(RT_LIB_SRC) $(RT_HDRS) $(RT_TEST_SRC) tests/c/golden.c $(RT_GEN_HDRS)
	gcc $(RT_STRICT) -O2 $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/golden.c -lm -o $@

$(RT_DIR)/test_refgen-%: $(RT_LIB_SRC) $(RT_HDRS) $(RT_TEST_SRC) tests/c/test_refgen.c
	@mkdir -p $(RT_DIR)
	gcc $(RT_STRICT) -O2 $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_refgen.c -lm -o $@

runtime-ctest: $(DEPS_STAMP) $(RT_DIR)/test_runtime-double $(RT_DIR)/test_runtime-float \
               $(RT_DIR)/test_refgen-double $(RT_DIR)/test_refgen-float
	$(RT_DIR)/test_runtime-double
	$(RT_DIR)/test_runtime-float
	$(RT_DIR)/test_refgen-double
	$(RT_DIR)/test_refgen-float

# golden vectors: the runtime's step = `vtolgen eval --backend c` (double: bit-identical;
# float on the host here, and on the Cortex-M4F in runtime-qemu)
runtime-golden: $(DEPS_STAMP) $(RT_DIR)/golden-double $(RT_DIR)/golden-float
	$(RT_DIR)/golden-double
	$(RT_DIR)/golden-float

# --- ASan + UBSan (clang; every report is fatal) -------------------------------------------
# Division by zero in floating point is IEEE 754 (Annex F), not undefined: the init test that
# makes k_alpha (24) overflow to Inf on purpose relies on it, so float-divide-by-zero is not
# enabled; the step's own "no division by zero" is checked with fenv in the tests.
RT_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1
$(RT_DIR)/asan-%: $(RT_LIB_SRC) $(RT_HDRS) $(RT_TEST_SRC) tests/c/test_runtime.c tests/c/golden.c tests/c/test_refgen.c $(RT_GEN_HDRS)
	@mkdir -p $(RT_DIR)/asan-$*.d
	clang $(RT_STRICT) $(RT_SAN) $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_runtime.c -lm -o $@
	clang $(RT_STRICT) $(RT_SAN) $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/golden.c -lm -o $@.d/golden
	clang $(RT_STRICT) $(RT_SAN) $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_refgen.c -lm -o $@.d/test_refgen
runtime-asan: $(DEPS_STAMP) $(RT_DIR)/asan-double $(RT_DIR)/asan-float
	@set -e -o pipefail; for p in double float; do \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(RT_DIR)/asan-$$p; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(RT_DIR)/asan-$$p.d/golden | tail -n 1; \
	  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 $(RT_DIR)/asan-$$p.d/test_refgen | tail -n 1; \
	done; echo "runtime-asan: ASan+UBSan clean (double, float)"

# --- valgrind memcheck (gcc -O1 -g) --------------------------------------------------------
$(RT_DIR)/vg-%: $(RT_LIB_SRC) $(RT_HDRS) $(RT_TEST_SRC) tests/c/test_runtime.c tests/c/test_refgen.c $(RT_GEN_HDRS)
	gcc $(RT_STRICT) -O1 -g $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_runtime.c -lm -o $@
	gcc $(RT_STRICT) -O1 -g $(call rt_prec_flag,$*) $(RT_INC) $(RT_LIB_SRC) $(RT_TEST_SRC) tests/c/test_refgen.c -lm -o $@-refgen
runtime-valgrind: $(DEPS_STAMP) $(RT_DIR)/vg-double $(RT_DIR)/vg-float
	@set -e -o pipefail; for p in double float; do \
	  valgrind -q --error-exitcode=3 --leak-check=full --errors-for-leak-kinds=all $(RT_DIR)/vg-$$p | tail -n 1; \
	  valgrind -q --error-exitcode=3 --leak-check=full --errors-for-leak-kinds=all $(RT_DIR)/vg-$$p-refgen | tail -n 1; \
	done; echo "runtime-valgrind: memcheck clean (double, float)"

# --- the closed-loop demo (exits 1 unless the position error shrank) ------------------------
# its parameters are configs/default.toml, written as a C initializer into build/
RT_DEMO_PARAMS := $(RT_DIR)/vtolgen_demo_params.h
$(RT_DEMO_PARAMS): configs/default.toml vtolgen/commands/export.py vtolgen/export.py $(STAMP)
	@mkdir -p $(RT_DIR)
	$(VTOLGEN) export --config configs/default.toml --out $@ --function vtolgen_demo_params --plant
$(RT_DIR)/demo-%: $(RT_LIB_SRC) $(RT_HDRS) runtime/examples/closed_loop_demo.c $(RT_DEMO_PARAMS)
	@mkdir -p $(RT_DIR)
	gcc $(RT_STRICT) -O2 $(call rt_prec_flag,$*) -Igenerated -Iruntime -I$(RT_DIR) $(RT_LIB_SRC) runtime/examples/closed_loop_demo.c -lm -o $@
runtime-demo: $(DEPS_STAMP) $(RT_DIR)/demo-double $(RT_DIR)/demo-float
	$(RT_DIR)/demo-double
	@set -o pipefail; $(RT_DIR)/demo-float | tail -n 2
	$(RT_DIR)/demo-double unwind
	$(RT_DIR)/demo-double unwind paper
	$(RT_DIR)/demo-float unwind

# --- CMake: what a flight stack's add_subdirectory sees -------------------------------------
runtime-cmake: $(DEPS_STAMP) $(RT_DEMO_PARAMS)
	@set -e; for p in double float; do \
	  opt=OFF; [ $$p = double ] || opt=ON; d=$(RT_DIR)/cmake-$$p; \
	  cmake -S . -B $$d -DVTOLGEN_FLOAT=$$opt -DVTOLGEN_BUILD_EXAMPLES=ON -DVTOLGEN_EXAMPLE_PARAMS_DIR=$(abspath $(RT_DIR)) -DCMAKE_BUILD_TYPE=Release >$$d.log 2>&1 || { cat $$d.log; exit 1; }; \
	  cmake --build $$d >>$$d.log 2>&1 || { cat $$d.log; exit 1; }; \
	  test -f $$d/libvtolgen_runtime.a; \
	  $$d/vtolgen_closed_loop_demo > $$d.demo.log || { cat $$d.demo.log; exit 1; }; tail -n 1 $$d.demo.log; \
	  echo "runtime-cmake: $$p: libvtolgen_runtime.a + demo built by CMake"; \
	done
