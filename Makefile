# cellwork -- one GNU Makefile.
#   make            build bin/cellwork
#   make run        set up, build, run studies/default.ini, write its HDF5 file and plots
#   make test       set up, build, run the test suite
#   make bench      speed against error (not part of the tests)
#   make asan       the test suite under -fsanitize=address,undefined
#   make studies    the studies (studies/cases.txt) on Snakemake: STUDY=..., SCALE=full|smoke
#   make report     out/studies/REPORT.md and its figures from the studies' HDF5 files
#   make test-cluster  a smoke study on a one-node Slurm cluster brought up here (root)
#   make regress    the golden cases (tests/golden/cases.txt) compared exactly: the guard of
#                   every change meant to keep results (about 3 minutes on 2 cores)
#   make deps       install missing Debian packages (as root) or print the apt-get line
#   make allocfail  every allocation of a small run and of each reader command made to
#                   fail in turn: each must exit cleanly (tests/allocfail/run.sh)
#   make fuzz       libFuzzer on the scene parser and the output readers, SECONDS each
#                   (default 60; clang, built in build-fuzz/)
# Modules: common/ (cw_: the error convention, the problem kind), material/ (mat_), bc/
# (bc_), cell/ (cell_); each is a static library and the tests of a module link only what
# the module needs.  Each module is compiled with its own include path, the ones of the
# modules below it and common/ only (material and bc: none; cell: both), so that a header
# included the wrong way (bc/ or material/ reaching into cell/) fails to build.

CC      ?= gcc
# -O3, not -O2 (session 28): the same results to the bit (every golden, the default life's
# summary) and compaction to RD 0.90 at N = 360 5.5 % faster (one thread, three runs each
# in turn: 16.56-16.68 s against 17.39-17.75 s), the path's 4x4 algebra (material/point.c)
# vectorized; at -O2 before the path integration it did not pay (README, session 25)
OPT     ?= -O3
SAN     ?=
BUILD   ?= build
PYTHON  ?= /usr/bin/python3

PKGS      := hdf5 gsl inih
CPPFLAGS  += -Icommon -D_XOPEN_SOURCE=700
INC_MAT   := -Imaterial
INC_BC    := -Ibc
INC_CELL  := -Icell -Imaterial -Ibc -I/usr/include/suitesparse \
             $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
# OpenMP: the element loop of the assembly runs on every core (cell/assemble.c); the
# thread count is OpenMP's (OMP_NUM_THREADS), and results do not depend on it
OMP       ?= -fopenmp
# Idle OpenMP threads sleep instead of spinning between two assemblies: measured on this
# 2-core machine (compaction to RD 0.85, N = 360), the same wall time when it is idle
# (6.6 s; 25 % less CPU), 14.5-15.2 s against 18.3-20.2 s when it is loaded (load 4).
# Every target's runs inherit it; set OMP_WAIT_POLICY to override.
export OMP_WAIT_POLICY ?= PASSIVE
CFLAGS    += -std=c11 $(OPT) -g -Wall -Wextra -Wshadow -MMD -MP $(SAN) $(OMP)
LDFLAGS   += $(SAN) $(OMP)
LDLIBS_MAT  := -lm
LDLIBS_BC   := $(shell pkg-config --libs gsl 2>/dev/null) -lm
LDLIBS_ALL  := -lgmsh -lumfpack -lcholmod -lamd -lcolamd -lsuitesparseconfig \
               $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lm
TESTLIBS    := -lcmocka

MAT_SRC  := $(wildcard material/*.c)
BC_SRC   := $(wildcard bc/*.c)
CELL_SRC := $(filter-out cell/main.c,$(wildcard cell/*.c))

obj = $(patsubst %.c,$(BUILD)/%.o,$(1))
LIBMAT  := $(BUILD)/libmat.a
LIBBC   := $(BUILD)/libbc.a
LIBCELL := $(BUILD)/libcell.a

TESTS_MAT  := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/material/test_*.c))
TESTS_BC   := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/bc/test_*.c))
TESTS_CELL := $(patsubst tests/%.c,$(BUILD)/tests/%,$(wildcard tests/cell/test_*.c))
TESTS      := $(TESTS_MAT) $(TESTS_BC) $(TESTS_CELL)

BIN ?= bin/cellwork

.PHONY: all run test check bench asan deps plots clean studies report snapshot test-cluster regress regress-update fuzz allocfail
all: $(BIN)

# the include path of each module (tests take their module's)
$(BUILD)/material/%.o $(BUILD)/tests/material/%.o: MOD_INC := $(INC_MAT)
$(BUILD)/bc/%.o $(BUILD)/tests/bc/%.o:             MOD_INC := $(INC_BC)
$(BUILD)/cell/%.o $(BUILD)/tests/cell/%.o:         MOD_INC := $(INC_CELL)

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(MOD_INC) $(CFLAGS) -c $< -o $@

$(LIBMAT): $(call obj,$(MAT_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^
$(LIBBC): $(call obj,$(BC_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^
$(LIBCELL): $(call obj,$(CELL_SRC))
	@mkdir -p $(dir $@)
	rm -f $@ && $(AR) rcs $@ $^

# the commit of the build (cell/commit.c): commit.h is rewritten only when it changes
COMMIT := $(shell git describe --always --dirty --abbrev=12 2>/dev/null || echo unknown)
$(BUILD)/commit.h: FORCE
	@mkdir -p $(dir $@)
	@echo '#define CELLWORK_COMMIT "$(COMMIT)"' > $@.tmp
	@cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@
$(BUILD)/cell/commit.o: $(BUILD)/commit.h
$(BUILD)/cell/commit.o: MOD_INC := $(INC_CELL) -I$(BUILD)
FORCE:

$(BIN): $(BUILD)/cell/main.o $(EXTRA_OBJ) $(LIBCELL) $(LIBBC) $(LIBMAT)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $(LDWRAP) $^ $(LDLIBS_ALL) -o $@

$(TESTS_MAT): $(BUILD)/tests/%: $(BUILD)/tests/%.o $(LIBMAT)
	$(CC) $(LDFLAGS) $^ $(TESTLIBS) $(LDLIBS_MAT) -o $@
$(TESTS_BC): $(BUILD)/tests/%: $(BUILD)/tests/%.o $(LIBBC)
	$(CC) $(LDFLAGS) $^ $(TESTLIBS) $(LDLIBS_BC) -o $@
$(TESTS_CELL): $(BUILD)/tests/%: $(BUILD)/tests/%.o $(LIBCELL) $(LIBBC) $(LIBMAT)
	$(CC) $(LDFLAGS) $^ $(TESTLIBS) $(LDLIBS_ALL) -o $@

# ---- set-up: Debian packages -------------------------------------------------------
DEB_PKGS := libsuitesparse-dev libgsl-dev libgmsh-dev libhdf5-dev hdf5-tools libinih-dev \
            libcmocka-dev python3-matplotlib python3-h5py pkg-config libopenblas0-serial \
            snakemake
deps:
	@missing=""; for p in $(DEB_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing:$$missing"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing || exit 1; \
	  else \
	    echo "missing Debian packages; run as root:"; \
	    echo "  apt-get install -y$$missing"; exit 1; \
	  fi; \
	fi

# ---- the default scene ---------------------------------------------------------------
OUT ?= out/default.h5
run: deps
	$(MAKE) $(BIN)
	@mkdir -p $(dir $(OUT))
	$(BIN) run studies/default.ini -o $(OUT)
	$(MAKE) plots OUT=$(OUT)
	@$(PYTHON) plots/summary.py $(OUT)

plots:
	$(PYTHON) plots/plot_all.py $(OUT)

# ---- tests -----------------------------------------------------------------------------
# tests/run.sh runs every test program (cmocka, TAP output) and closes with the counts.
test: deps
	$(MAKE) check

check: $(BIN) $(TESTS)
	@CELLWORK_BIN=$(BIN) sh tests/run.sh $(TESTS)
	@sh tests/studies_smoke.sh $(BIN)

asan:
	$(MAKE) BUILD=build-asan BIN=build-asan/cellwork OPT=-O1 \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer" check

# ---- fuzz: libFuzzer (clang) on the scene parser and the output readers (tests/fuzz) -----
FUZZ_PKGS  := clang libclang-rt-dev libomp-dev
FUZZ_BUILD := build-fuzz
SECONDS    ?= 60
fuzz:
	$(MAKE) deps DEB_PKGS="$(DEB_PKGS) $(FUZZ_PKGS)"
	$(MAKE) CC=clang BUILD=$(FUZZ_BUILD) OPT=-O1 \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer -fsanitize=fuzzer-no-link" \
	  $(FUZZ_BUILD)/fuzz_scene $(FUZZ_BUILD)/fuzz_output
	sh tests/fuzz/run.sh $(FUZZ_BUILD) $(SECONDS)

$(BUILD)/tests/fuzz/%.o: MOD_INC := $(INC_CELL)
$(BUILD)/fuzz_%: $(BUILD)/tests/fuzz/fuzz_%.o $(LIBCELL) $(LIBBC) $(LIBMAT)
	$(CC) $(LDFLAGS) -fsanitize=fuzzer $(filter %.o %.a,$^) $(LDLIBS_ALL) -o $@

# ---- allocfail: every allocation of a small run and of each reader made to fail ----------
# (tests/allocfail: -Wl,--wrap counts cellwork's own allocations; ASan+UBSan build)
AF_BUILD := build-af
AF_WRAP  := -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=strdup
allocfail: deps
	$(MAKE) $(BIN)
	$(MAKE) BUILD=$(AF_BUILD) BIN=$(AF_BUILD)/cellwork OPT=-O1 EXTRA_OBJ=$(AF_BUILD)/tests/allocfail/wrap.o \
	  SAN="-fsanitize=address,undefined -fno-omit-frame-pointer" LDWRAP="$(AF_WRAP)" $(AF_BUILD)/cellwork
	sh tests/allocfail/run.sh $(AF_BUILD)/cellwork $(BIN)

# ---- regress: golden outputs, compared exactly (tests/regress.sh) ----------------------------
# REGRESS_CASES="tiny r24" for a subset; make regress-update rewrites the goldens (only in a
# commit that changes results on purpose, says so and gives the measured change)
regress: deps
	$(MAKE) $(BIN)
	sh tests/regress.sh $(BIN)

regress-update: deps
	$(MAKE) $(BIN)
	sh tests/regress.sh --update $(BIN)

# ---- bench -------------------------------------------------------------------------
# BENCH=hertz|compaction|pipeline|steps|fine runs one group only; BENCH_ARGS are passed on
# (--spread K: every case K times with the Krylov tolerance and solver.step_plastic moved,
# and their spread;
# --set section.key=value: a lever on every case)
bench: deps
	$(MAKE) $(BIN)
	$(BIN) bench $(if $(BENCH),--only $(BENCH)) $(BENCH_ARGS)

# ---- studies: Snakemake runs the case list studies/cases.txt (studies/Snakefile) ---------------
#   make studies [STUDY=mesh|cohesion|density|validation|speed] [SCALE=full|smoke] [CORES=n]
#   make report [SCALE=...]     out/studies/REPORT.md and its figures, from the HDF5 files
# Outputs go to out/studies/SCALE/NAME.h5.  A rerun runs only the cases without a result
# (missing, failed, killed); a killed case goes on from its checkpoint.  A case that fails
# is reported (make studies exits non-zero, the report lists it) and the others go on.
STUDY_OUT ?= out/studies
STUDY     ?= all
SCALE     ?= full
CORES     ?= all
SNAKEMAKE ?= snakemake
SNAKE_ARGS = -s studies/Snakefile --keep-going --rerun-incomplete \
             --rerun-triggers mtime params input \
             --config scale=$(SCALE) study=$(STUDY) out=$(STUDY_OUT) bin=$(BIN)
studies: deps
	$(MAKE) $(BIN)
	@mkdir -p $(STUDY_OUT) && echo $(SCALE) > $(STUDY_OUT)/last-scale
	$(SNAKEMAKE) $(SNAKE_ARGS) --cores $(CORES)

# the scale of the last `make studies` unless SCALE is given
report:
	$(PYTHON) studies/report.py --out $(STUDY_OUT) \
	  $(if $(filter command line environment,$(origin SCALE)),--scale $(SCALE))

# the committed snapshot of the full studies' report: studies/results/ (REPORT.md, figures,
# tables), from the files in $(STUDY_OUT)/full
snapshot:
	$(PYTHON) studies/report.py --out $(STUDY_OUT) --scale full
	@mkdir -p studies/results && rm -f studies/results/report-*.png studies/results/*.csv
	cp $(STUDY_OUT)/REPORT.md $(STUDY_OUT)/report-*.png $(STUDY_OUT)/*.csv studies/results/

# a one-node Slurm cluster on this machine (root: munge, slurmctld, slurmd) runs a smoke
# study through Snakemake's Slurm executor; not part of `make test` (tests/cluster/run.sh)
CLUSTER_PKGS := slurm-wlm munge
test-cluster:
	$(MAKE) deps DEB_PKGS="$(DEB_PKGS) $(CLUSTER_PKGS)"
	$(MAKE) $(BIN)
	sh tests/cluster/run.sh $(BIN)

clean:
	rm -rf build build-asan build-fuzz build-af bin

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
