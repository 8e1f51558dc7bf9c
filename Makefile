# KeyRig's single entry point.  Every target creates the bpy venv it needs (see requirements/).
#
#   make demo       venv + build + the demo job (writes out/)
#   make test       the whole suite on the newest Blender the machine's python3 supports
#   make test-all   the suite on every supported Blender (4.2 LTS, 4.5 LTS, 5.0, 5.2 LTS, 5.3)
#   make build      dist/keyrig-<version>.zip, built and validated by Blender's own tool
#   make bench      the benchmarks, printing ratios measured in one process

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c

# bpy 4.2-5.0 ship wheels for Python 3.11 only, bpy 5.1+ for Python 3.13 only.
PYTHON_311 ?= python3
PYTHON_313 ?= env PYENV_VERSION=3.13.0 python
BLENDERS_311 := 4.2.23 4.5.15 5.0.1
BLENDERS_313 := 5.2.4 5.3.0
BLENDERS := $(BLENDERS_311) $(BLENDERS_313)

MACHINE_PYTHON := $(shell python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])')
ifeq ($(MACHINE_PYTHON),3.13)
BLENDER ?= $(lastword $(BLENDERS_313))
else
BLENDER ?= $(lastword $(BLENDERS_311))
endif

VENV_ROOT := .venv
venv_python = $(VENV_ROOT)/bpy-$(1)/bin/python
python_for = $(if $(filter $(1),$(BLENDERS_313)),$(PYTHON_313),$(PYTHON_311))
PY := $(call venv_python,$(BLENDER))
VERSION := $(shell sed -n 's/^version = "\(.*\)"/\1/p' blender_manifest.toml)
ZIP := dist/keyrig-$(VERSION).zip
PYTEST_ARGS ?=

.PHONY: demo pictures test test-all build bench venv clean
.DEFAULT_GOAL := test

# A venv per Blender version; the stamp is remade when its requirements change.
$(VENV_ROOT)/bpy-%/.installed: requirements/bpy-%.txt requirements/dev.txt
	rm -rf $(VENV_ROOT)/bpy-$*
	$(call python_for,$*) -m venv $(VENV_ROOT)/bpy-$*
	$(call venv_python,$*) -m pip install --quiet --disable-pip-version-check -r requirements/bpy-$*.txt
	touch $@

venv: $(VENV_ROOT)/bpy-$(BLENDER)/.installed

$(ZIP): $(VENV_ROOT)/bpy-$(BLENDER)/.installed blender_manifest.toml $(shell git ls-files addon presets 2>/dev/null)
	$(PY) tools/build_extension.py build --output-dir dist
	$(PY) tools/build_extension.py validate $(ZIP)

build: $(ZIP)

demo: build
	$(PY) demo/run.py --out out

# The README's pictures are the demo's own output, so they never go stale.
pictures: demo
	cp out/basis-functions.png out/interpolators.png out/retiming.png out/ffd.png docs/images/

test: venv
	$(PY) -m pytest $(PYTEST_ARGS)

# Every version runs even when one fails, so the log shows the whole matrix; the exit code is
# non-zero if any version failed.
test-all: $(foreach blender,$(BLENDERS),$(VENV_ROOT)/bpy-$(blender)/.installed)
	@failed=""; \
	for blender in $(BLENDERS); do \
	  echo "=== bpy $$blender"; \
	  start=$$(date +%s); \
	  if $(VENV_ROOT)/bpy-$$blender/bin/python -m pytest $(PYTEST_ARGS); then result=passed; \
	  else result=FAILED; failed="$$failed $$blender"; fi; \
	  echo "=== bpy $$blender: $$result in $$(( $$(date +%s) - start )) s"; \
	done; \
	if [ -n "$$failed" ]; then echo "test-all: failed on:$$failed"; exit 1; fi; \
	echo "test-all: passed on $(BLENDERS)"

bench: venv
	$(PY) benchmarks/run.py

clean:
	rm -rf dist out .pytest_cache
