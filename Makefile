# The two commands: `make demo` and `make test`. Each installs what is missing first.
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test bootstrap lint pytest bench clean

bootstrap:
	@scripts/bootstrap

demo: bootstrap
	$(BIN)/vgpn kobuki demo

test: bootstrap lint pytest

lint: bootstrap
	$(BIN)/ruff check .

pytest: bootstrap
	$(BIN)/pytest

bench: bootstrap
	$(BIN)/vgpn bench all

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
