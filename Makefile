# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench characterize vessel clean install-service

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test,campaign]'
	# MAVProxy as a real ground station for tests; --no-deps skips its GUI stack (wx, opencv).
	$(PY) -m pip install -q --no-deps 'mavproxy>=1.8.70'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/companion demo --out out/demo

test: $(STAMP)
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q -n auto --dist loadfile

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: $(STAMP)
	$(VENV)/bin/companion bench --out bench

characterize: $(STAMP)
	$(VENV)/bin/companion sitl --characterize --out docs/figures

vessel: $(STAMP)
	$(VENV)/bin/companion identify --sitl --out config/vessels/sitl_boat.yaml --plots docs/figures/identification

# The service on this machine: the wheel into $(PREFIX)/venv (outside any home: the unit has ProtectHome),
# then the units and /etc/companion/. Needs root; SITL=1 also installs the bench SITL unit.
PREFIX ?= /opt/asv-companion
install-service: $(STAMP)
	rm -rf build/dist && $(PY) -m pip wheel -q --no-deps --no-build-isolation -w build/dist .
	test -x $(PREFIX)/venv/bin/python || $(PYTHON) -m venv $(PREFIX)/venv
	$(PREFIX)/venv/bin/python -m pip install -q build/dist/asv_companion-*.whl
	$(PREFIX)/venv/bin/python -m pip install -q --force-reinstall --no-deps build/dist/asv_companion-*.whl
	$(PREFIX)/venv/bin/companion install-service $(if $(SITL),--sitl)

clean:
	rm -rf $(VENV) out build *.egg-info
