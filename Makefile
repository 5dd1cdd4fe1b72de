# Every target provisions the environment first (idempotent; seconds once cached).
RUN := scripts/run

.PHONY: test demo shell provision bench
test:        ## host checks of scripts/run, then the whole suite on 1 and 2 MPI ranks
	scripts/test-host
	$(RUN) scripts/test-all
demo:        ## the paper's default case; pictures in results/demo/
	$(RUN) python demos/paper_default.py --output results/demo
provision:   ## only build/refresh the environment and precompile the kernels (python -m emsolver.precompile)
	scripts/provision
shell:       ## an interactive shell inside the environment
	$(RUN) bash
bench:       ## the benchmarks in benchmarks/ (slow; prints measured ratios)
	$(RUN) bash -c 'for b in benchmarks/bench_*.py; do python $$b; done'
