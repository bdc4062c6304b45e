# visgrasp-lite: the two commands are `make book` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
PROFILE ?= fast
BIN    := $(VENV)/bin
# Real datasets: the user's copies, never downloaded.  DATA_ROOT holds coil-100/ and cornell/;
# by default the development layout ../shared/data is used when it exists.
DATA_ROOT ?= $(wildcard ../shared/data)
ifneq ($(strip $(DATA_ROOT)),)
export VISGRASP_COIL100 ?= $(abspath $(DATA_ROOT))/coil-100
export VISGRASP_CORNELL ?= $(abspath $(DATA_ROOT))/cornell
endif
STAMP  := $(VENV)/.installed
# results records of every run (notebooks execute in chapters/, so give an absolute path)
export VISGRASP_RESULTS ?= $(abspath results)
# torch threads of every run (numbers depend on it; each record stores it)
export VISGRASP_THREADS ?= 2

.PHONY: book test venv unit notebooks clean data bench

venv: $(STAMP)

$(STAMP): environment.txt pyproject.toml
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r environment.txt
	$(BIN)/python -m pip install --quiet --no-deps --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 --display-name "Python 3 (visgrasp-lite)" >/dev/null
	@touch $(STAMP)

# chapters executed at once by `make book`, each with VISGRASP_THREADS / LANES torch threads.
# 1 (default): the numbers of 2 threads per network; 2 measured 10 % faster here (21 min 52 s),
# with every network on one thread, which changes their numbers, at times by a point or more (see README).
LANES ?= 1

## make book: set up, execute every chapter on the embedded default data (PROFILE=fast), LANES at a
## time, into the cache the HTML build reads, and build the HTML book
book: $(STAMP)
	VISGRASP_PROFILE=$(PROFILE) PATH=$(abspath $(BIN)):$$PATH $(BIN)/python book/execute.py --lanes $(LANES)
	VISGRASP_PROFILE=$(PROFILE) PATH=$(abspath $(BIN)):$$PATH $(BIN)/jupyter-book build . \
		--config book/_config.yml --toc book/_toc.yml -W --keep-going --all
	@echo "Book: $(abspath _build/html/index.html)"

## make test: set up, unit tests, then every chapter under nbmake in the smoke profile
test: unit notebooks

unit: $(STAMP)
	VISGRASP_PROFILE=smoke $(BIN)/python -m pytest -q -p no:cacheprovider tests

# the chapters two at a time (pytest-xdist), each kernel on one thread and one worker, in the book's
# order (longest first measured slower from a fresh clone: 295 s against 258 s); the log lists each
# chapter's seconds.  numpy's BLAS and OpenMP are held to one thread too: with their default of one
# per core, two lanes ran 4 threads on the 2 cores (empty data cache, this machine: 163 and 176 s
# without, 143 and 143 s with; chapter 05 60 and 69 s against 42 and 44 s)
notebooks: $(STAMP)
	VISGRASP_PROFILE=smoke VISGRASP_THREADS=1 VISGRASP_WORKERS=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 \
		MKL_NUM_THREADS=1 PATH=$(abspath $(BIN)):$$PATH $(BIN)/python -m pytest -q \
		-n 2 --nbmake --nbmake-kernel=python3 --nbmake-timeout=600 -p no:cacheprovider --durations=0 chapters/*.ipynb

data: $(STAMP)
	VISGRASP_PROFILE=$(PROFILE) $(BIN)/visgrasp data prepare

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_synthetic.py
	$(BIN)/python benchmarks/bench_cnn.py
	$(BIN)/python benchmarks/bench_fcrn.py
	$(BIN)/python benchmarks/bench_realtime.py
	$(BIN)/python benchmarks/bench_grid.py

clean:
	rm -rf _build .pytest_cache
