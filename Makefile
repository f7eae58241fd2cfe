# The two quick-start commands: `make demo` (the main job on the built-in surface) and
# `make test` (the whole test suite). Both install lavapipe when no Vulkan driver is present.
export NODEVICE_SELECT := 1

.PHONY: demo test lint bench vulkan

vulkan:
	@scripts/ensure-vulkan.sh

demo: vulkan
	cargo run --release --quiet -- info
	cargo run --release --quiet -- masking --theta 60 --phi 0 --method exact --periodic

test: vulkan
	cargo test --workspace

lint:
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings

bench:
	cargo bench --workspace
