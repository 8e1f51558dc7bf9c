# KeyRig's single entry point.  Every target creates the bpy venv it needs (see requirements/).
#
#   make demo       venv + build + the demo job (writes out/)
#   make test       the whole suite on the newest Blender the machine's python3 supports
#   make test-all   the suite on every supported Blender (4.2 LTS, 4.5 LTS, 5.0, 5.2 LTS, 5.3), with
#                   the full fault-injection set (tests/faults/) instead of its bounded one
#   make build      dist/keyrig-<version>.zip, built and validated by Blender's own tool
#   make bench      the benchmarks, printing ratios measured in one process
#   make test-blender  the suite inside real Blender binaries (Debian 13's 4.3.2, then Debian
#                   unstable's 5.2), each followed by its GUI's screenshots in out/blender/<suite>/
#                   (needs root: builds and caches a Debian root per Blender)
#   make pictures   the README's plots (the demo's), shrunk into docs/images/
#   make screenshots   the README's screenshots of the real UI (the newest Blender, unstable's),
#                   shrunk into docs/images/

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

.PHONY: demo pictures screenshots test test-all test-blender build bench venv clean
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

# The README's pictures are the demo's own output and the real Blender's screenshots, so they never
# go stale; tools/small_png.py keeps each to tens of kilobytes.
pictures: demo
	$(PY) tools/small_png.py --width 1200 out/basis-functions.png out/interpolators.png out/retiming.png out/spatial-paths.png docs/images/
	$(PY) tools/small_png.py --width 1200 --photo out/ffd.png out/ffd-character.png out/wire.png docs/images/

test: venv
	$(PY) -m pytest $(PYTEST_ARGS)

# Every version runs even when one fails, so the log shows the whole matrix; the exit code is
# non-zero if any version failed.
test-all: $(foreach blender,$(BLENDERS),$(VENV_ROOT)/bpy-$(blender)/.installed)
	@failed=""; \
	for blender in $(BLENDERS); do \
	  echo "=== bpy $$blender"; \
	  start=$$(date +%s); \
	  if KEYRIG_FAULTS=full $(VENV_ROOT)/bpy-$$blender/bin/python -m pytest $(PYTEST_ARGS); then result=passed; \
	  else result=FAILED; failed="$$failed $$blender"; fi; \
	  echo "=== bpy $$blender: $$result in $$(( $$(date +%s) - start )) s"; \
	done; \
	if [ -n "$$failed" ]; then echo "test-all: failed on:$$failed"; exit 1; fi; \
	echo "test-all: passed on $(BLENDERS)"

# The real-Blender tier (tools/real_blender/): Debian's Blender in debootstrapped roots, one per
# suite (trixie: Blender 4.3.2, sid: 5.2), each cached in REAL_BLENDER_CACHE and rebuilt when what
# goes into it changes.
REAL_BLENDER_CACHE ?= /var/cache/keyrig/real-blender
DEBIAN_MIRROR ?= http://deb.debian.org/debian
REAL_BLENDER := REAL_BLENDER_CACHE=$(REAL_BLENDER_CACHE) DEBIAN_MIRROR=$(DEBIAN_MIRROR) PYTHON=$(PY) \
	tools/real_blender/root.sh
IN_ROOT := $(CURDIR)/tools/real_blender/in_root.sh
REAL_BLENDER_SUITES := trixie sid
SCREENSHOTS := out/blender
# The README's screenshots come from the newest Blender.
SCREENSHOT_SUITE := sid

# Every part of every root runs even when an earlier one fails (a root that cannot be built skips
# its own two), so the log shows both Blenders; the exit code is non-zero if any part failed.
test-blender: $(ZIP)
	@failed=""; \
	for suite in $(REAL_BLENDER_SUITES); do \
	  if $(REAL_BLENDER) ensure $$suite; then \
	    $(REAL_BLENDER) run $$suite $(IN_ROOT) pytest $(PYTEST_ARGS) || failed="$$failed $$suite:pytest"; \
	    $(REAL_BLENDER) run $$suite $(IN_ROOT) gui $(CURDIR)/$(ZIP) $(CURDIR)/$(SCREENSHOTS)/$$suite || \
	      failed="$$failed $$suite:gui"; \
	  else failed="$$failed $$suite:root"; fi; \
	done; \
	if [ -n "$$failed" ]; then echo "test-blender: failed:$$failed"; exit 1; fi; \
	echo "test-blender: passed in the $(REAL_BLENDER_SUITES) roots"

screenshots: $(ZIP)
	$(REAL_BLENDER) ensure $(SCREENSHOT_SUITE)
	$(REAL_BLENDER) run $(SCREENSHOT_SUITE) $(IN_ROOT) gui $(CURDIR)/$(ZIP) $(CURDIR)/$(SCREENSHOTS)/$(SCREENSHOT_SUITE)
	$(PY) tools/small_png.py $(SCREENSHOTS)/$(SCREENSHOT_SUITE)/*.png docs/images/

bench: venv
	$(PY) benchmarks/run.py

clean:
	rm -rf dist out .pytest_cache
