# mk/reliability.mk — reliability checks of the C (docs/reliability.md):
#   make fuzz        libFuzzer campaign on the controller object (verify/reliability/fuzz/), for
#                    FUZZ_TIME seconds per precision (FUZZ_PRECISIONS), one job
#   make fuzz-merge  fold the campaign's new inputs into the committed corpus (minimized)
#   make soak        the one-hour 1 kHz float flight with sensor faults (verify/reliability/soak_driver.py)
#   make lint        cppcheck (and clang-tidy) on runtime/ and generated/
# and, in `make test` (TEST_STEPS): the corpus replay, the crash reproducers, a short soak,
# the determinism checks, lint.

REL_BUILD := build/reliability
REL_GEN_SRC := $(wildcard generated/*.c)
REL_RT_SRC := runtime/vtolgen_runtime.c
REL_HDRS := $(wildcard generated/*.h) $(wildcard runtime/*.h) $(wildcard verify/reliability/fuzz/*.h)
REL_INC := -Igenerated -Iruntime -Iverify/reliability/fuzz
# Sanitizers: ASan + UBSan, every report fatal (-fno-sanitize-recover) so the fuzzer and the
# replay stop on it. -ffp-contract=off: clang's default would be allowed to fuse a*b+c into an
# FMA on targets that have one; the shipped build (gcc -std=c99) never fuses, and the harness
# recomputes the runtime's Euler step bitwise (invariant I6), so both must round alike.
REL_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all
REL_CFLAGS := -std=c99 -g -O1 -Wall -Wextra -Wpedantic -Wshadow -Werror -ffp-contract=off
REL_FLOAT_double :=
REL_FLOAT_float := -DVTOLGEN_FLOAT
FUZZ_TIME ?= 300
FUZZ_PRECISIONS ?= double float
FUZZ_MAX_LEN ?= 1024
REL_FUZZ_HARNESS := verify/reliability/fuzz/fuzz_step.c

.PHONY: fuzz fuzz-build fuzz-replay fuzz-crashes fuzz-merge fuzz-seeds soak soak-short \
        reliability-determinism lint lint-cppcheck lint-clang-tidy

$(REL_BUILD)/replay-%: $(REL_FUZZ_HARNESS) verify/reliability/fuzz/replay.c $(REL_RT_SRC) $(REL_GEN_SRC) $(REL_HDRS) | $(DEPS_STAMP)
	@mkdir -p $(REL_BUILD)
	clang $(REL_CFLAGS) $(REL_SAN) $(REL_FLOAT_$*) $(REL_INC) $(REL_FUZZ_HARNESS) verify/reliability/fuzz/replay.c \
	  $(REL_RT_SRC) $(REL_GEN_SRC) -lm -o $@

$(REL_BUILD)/fuzz-%: $(REL_FUZZ_HARNESS) $(REL_RT_SRC) $(REL_GEN_SRC) $(REL_HDRS) | $(DEPS_STAMP)
	@mkdir -p $(REL_BUILD)
	clang $(REL_CFLAGS) -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all $(REL_FLOAT_$*) \
	  $(REL_INC) $(REL_FUZZ_HARNESS) $(REL_RT_SRC) $(REL_GEN_SRC) -lm -o $@

fuzz-build: $(REL_BUILD)/fuzz-double $(REL_BUILD)/fuzz-float $(REL_BUILD)/replay-double $(REL_BUILD)/replay-float

# The committed corpus (hand-made seeds + the minimized findings of past campaigns), replayed
# without libFuzzer's engine, in both precisions: every invariant of fuzz_step.c on every input.
fuzz-replay: $(REL_BUILD)/replay-double $(REL_BUILD)/replay-float
	$(REL_BUILD)/replay-double verify/reliability/fuzz/corpus
	$(REL_BUILD)/replay-float verify/reliability/fuzz/corpus

# Crash reproducers found by the fuzzer (verify/reliability/fuzz/crashes/README.md): each must pass once
# the bug it shows is fixed. While a bug is open this step fails, on purpose.
fuzz-crashes: $(REL_BUILD)/replay-double $(REL_BUILD)/replay-float
	@if ls verify/reliability/fuzz/crashes/* 2>/dev/null | grep -qv README; then \
	  set -e; for f in $$(ls verify/reliability/fuzz/crashes/* | grep -v README); do \
	    $(REL_BUILD)/replay-double -q $$f; $(REL_BUILD)/replay-float -q $$f; done; \
	else echo "fuzz-crashes: no crash reproducer"; fi

fuzz-seeds: $(STAMP)
	$(PY) verify/reliability/fuzz/make_seeds.py verify/reliability/fuzz/corpus

# The campaign: new inputs go to build/ (not committed); artifacts (crashes) to build/ too:
# copy a real one to verify/reliability/fuzz/crashes/ after minimizing it (-minimize_crash=1).
fuzz: $(REL_BUILD)/fuzz-double $(REL_BUILD)/fuzz-float
	@for p in $(FUZZ_PRECISIONS); do \
	  mkdir -p $(REL_BUILD)/corpus-$$p $(REL_BUILD)/artifacts-$$p; \
	  echo "fuzz ($$p): $(FUZZ_TIME) s"; \
	  $(REL_BUILD)/fuzz-$$p -max_total_time=$(FUZZ_TIME) -max_len=$(FUZZ_MAX_LEN) -timeout=10 \
	    -print_final_stats=1 -artifact_prefix=$(REL_BUILD)/artifacts-$$p/ \
	    $(REL_BUILD)/corpus-$$p verify/reliability/fuzz/corpus 2>&1 | tee $(REL_BUILD)/fuzz-$$p.log | \
	    grep -E '^(#[0-9]+ +DONE|stat::|==|SUMMARY|INVARIANT|fuzz_step)' ; \
	done

# Set-cover merge (the fewest inputs that keep every coverage feature) of the committed corpus
# and the campaigns' inputs. The hand-made seeds stay; the other inputs (named by their sha1)
# are replaced by the merge, which covers every feature of the old ones too. Commit the result.
fuzz-merge: $(REL_BUILD)/fuzz-double
	rm -rf $(REL_BUILD)/merged && mkdir -p $(REL_BUILD)/merged
	$(REL_BUILD)/fuzz-double -set_cover_merge=1 -max_len=$(FUZZ_MAX_LEN) $(REL_BUILD)/merged \
	  verify/reliability/fuzz/corpus $(wildcard $(REL_BUILD)/corpus-double) $(wildcard $(REL_BUILD)/corpus-float)
	@seeds=$$(sha1sum verify/reliability/fuzz/corpus/seed_* | cut -d' ' -f1); \
	for f in verify/reliability/fuzz/corpus/*; do b=$$(basename $$f); \
	  case $$b in seed_*) ;; *) [ -e $(REL_BUILD)/merged/$$b ] || rm $$f ;; esac; done; \
	for f in $(REL_BUILD)/merged/*; do b=$$(basename $$f); \
	  echo "$$seeds" | grep -q $$b || cp $$f verify/reliability/fuzz/corpus/$$b; done; \
	echo "fuzz-merge: verify/reliability/fuzz/corpus now holds $$(ls verify/reliability/fuzz/corpus | wc -l) inputs (commit them)"

# --- soak (verify/reliability/soak_driver.py drives verify/reliability/soak/soak.c, the float runtime in the loop) ----------
soak: $(STAMP) $(DEPS_STAMP)
	$(VTOLGEN) soak long --json $(REL_BUILD)/soak-long.json --plot $(REL_BUILD)/soak-long.png

soak-short: $(STAMP) $(DEPS_STAMP)
	$(VTOLGEN) soak short --json $(REL_BUILD)/soak-short.json

# --- determinism: runs, instances, -O0/-O2, gcc/clang (bound: 0 ulp; docs/reliability.md) ---
reliability-determinism: $(STAMP) $(DEPS_STAMP)
	$(VTOLGEN) soak determinism --json $(REL_BUILD)/determinism.json

# --- static analysis --------------------------------------------------------------------------
# cppcheck on the shipped C (runtime/: the library and its examples) and on the C around it
# (tests/c/, verify/reliability/ fuzz and soak drivers, verify/m4f/ start-up) in both precisions, and on generated/ in one: generated/*.c contain no
# preprocessor conditional, the float build only changes vtolgen_real.h's typedef and literal
# suffix. There one configuration is checked, named by -DVTOLGEN_CPPCHECK (a -D makes cppcheck
# check only the configuration given): the C99, non-ARM build (VTOLGEN_RELOAD a plain read,
# VTOLGEN_RESTRICT restrict). Left to cppcheck, vtolgen_real.h's conditionals (__arm__,
# __cplusplus, __FAST_MATH__) would each be a configuration of its own, and one configuration of
# each of the two large files costs ~6 min on one core (the two run in parallel). Suppressions, each with
# its reason: mk/reliability-cppcheck.suppressions. Results are cached in build/.
# clang-tidy (path-sensitive clang static analyzer, bugprone, cert) on the shipped C only
# (runtime/*.c, generated/*.c), both precisions: on the test programs its cert-err33-c (unused
# printf results) and suspicious-memory-comparison (our deliberate bitwise memcmp) are noise.
REL_CPPCHECK := cppcheck --enable=warning,style,performance,portability --std=c99 --inline-suppr \
  --quiet --error-exitcode=1 --suppressions-list=mk/reliability-cppcheck.suppressions \
  --template='{file}:{line}: {severity}: {id}: {message}' -Igenerated -Iruntime -Iverify/reliability/fuzz -Iverify/m4f \
  -Iverify/reliability/soak -Itests/c
REL_CPPCHECK_DIRS := runtime tests/c verify/reliability/fuzz verify/reliability/soak verify/m4f
REL_TIDY_CHECKS := -*,clang-analyzer-*,bugprone-*,cert-*,-bugprone-easily-swappable-parameters

lint: lint-cppcheck lint-clang-tidy
	@echo "lint: cppcheck and clang-tidy clean on runtime/ and generated/"

lint-cppcheck: | $(DEPS_STAMP)
	@mkdir -p $(REL_BUILD)/cppcheck-double $(REL_BUILD)/cppcheck-float $(REL_BUILD)/cppcheck-gen
	$(REL_CPPCHECK) -UVTOLGEN_FLOAT --cppcheck-build-dir=$(REL_BUILD)/cppcheck-double $(REL_CPPCHECK_DIRS)
	$(REL_CPPCHECK) -DVTOLGEN_FLOAT --cppcheck-build-dir=$(REL_BUILD)/cppcheck-float $(REL_CPPCHECK_DIRS)
	$(REL_CPPCHECK) -j2 -UVTOLGEN_FLOAT -DVTOLGEN_CPPCHECK --cppcheck-build-dir=$(REL_BUILD)/cppcheck-gen generated

lint-clang-tidy: | $(DEPS_STAMP)
	@command -v clang-tidy >/dev/null || { echo "lint: clang-tidy is not installed (it is in the Makefile's APT_PACKAGES: rm $(DEPS_STAMP) && make deps)"; exit 1; }
	clang-tidy --quiet --warnings-as-errors='*' --checks='$(REL_TIDY_CHECKS)' runtime/*.c generated/*.c -- -std=c99 -Igenerated -Iruntime
	clang-tidy --quiet --warnings-as-errors='*' --checks='$(REL_TIDY_CHECKS)' runtime/*.c generated/*.c -- -std=c99 -DVTOLGEN_FLOAT -Igenerated -Iruntime

TEST_STEPS += fuzz-replay fuzz-crashes soak-short reliability-determinism lint

# Exploratory, not in `make test`: the corpus replayed with UBSan's float-divide-by-zero too
# (not part of -fsanitize=undefined: under IEEE 754 / C99 Annex F x/0 is defined, +-Inf).
# It shows where the generated code divides by zero in a branch it then discards (the stable
# forms compute both sides and select): harmless by default, a trap where a flight stack
# enables FE_DIVBYZERO exceptions (docs/reliability.md, "Floating-point exceptions").
fuzz-fpe: $(REL_FUZZ_HARNESS) verify/reliability/fuzz/replay.c $(REL_RT_SRC) $(REL_GEN_SRC) $(REL_HDRS) | $(DEPS_STAMP)
	@mkdir -p $(REL_BUILD)
	clang $(REL_CFLAGS) $(REL_SAN) -fsanitize=float-divide-by-zero $(REL_INC) $(REL_FUZZ_HARNESS) \
	  verify/reliability/fuzz/replay.c $(REL_RT_SRC) $(REL_GEN_SRC) -lm -o $(REL_BUILD)/replay-fpe-double
	@n=0; t=0; for f in verify/reliability/fuzz/corpus/*; do t=$$((t+1)); \
	  $(REL_BUILD)/replay-fpe-double -q $$f >/dev/null 2>$(REL_BUILD)/fpe.err || { n=$$((n+1)); \
	  grep -o 'vtolgen_[a-z_]*\.c:[0-9]*' $(REL_BUILD)/fpe.err | head -1; }; done | sort | uniq -c; \
	  echo "fuzz-fpe: corpus inputs with a division by zero, by first location (above)"
