# mk/bench.mk — `make bench`: speed, size and accuracy of the generated controller against the
# hand-written C, a plain CasADi build, the CasADi Function and the numpy transcription, in one
# run (verify/bench/run.py, docs/performance.md). `make bench-docs` also rewrites the table block of
# docs/performance.md and its plot. (`vtolgen bench --quick` runs in `make test` through
# tests/test_bench_cli.py.)
# `make bench-refgen`: the reference generator's instructions per step beside the controller's
# on the Cortex-M4F (verify/bench/refgen.py; part of `make bench`, its block in
# docs/performance.md rewritten by `make bench-docs`).
# `make bench-diagonal` (also the last step of `make bench`): the same run on the diagonal
# generation (`vtolgen generate --diagonal` into build/diag; docs/performance.md, "The diagonal
# generation").
.PHONY: bench bench-docs bench-refgen bench-diagonal

bench: $(STAMP) $(DEPS_STAMP) bench-refgen
	$(VTOLGEN) bench --json build/bench.json --markdown build/bench.md --plot build/bench.png
	$(MAKE) --no-print-directory bench-diagonal

bench-diagonal: $(STAMP) $(DEPS_STAMP)
	$(VTOLGEN) generate --diagonal --out build/diag
	$(VTOLGEN) bench --generated build/diag --json build/bench-diag.json --markdown build/bench-diag.md

bench-refgen: $(STAMP) $(DEPS_STAMP)
	$(PY) -m vtolgen.verify.bench.refgen

bench-docs: $(STAMP) $(DEPS_STAMP)
	$(VTOLGEN) bench --json build/bench.json --plot docs/performance.png --update-doc docs/performance.md
	$(PY) -m vtolgen.verify.bench.refgen --update-doc docs/performance.md
