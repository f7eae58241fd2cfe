# The two quick-start commands: `make demo` (the main job on the built-in surface) and
# `make test` (the whole test suite). Both install lavapipe when no Vulkan driver is present.
export NODEVICE_SELECT := 1

.PHONY: demo test lint bench vulkan

vulkan:
	@scripts/ensure-vulkan.sh

demo: vulkan
	cargo run --release --quiet -- sweep --theta 0:80:10 --phi 0,45 --method both --resolution 4096 --periodic --out facetvis-out/demo

test: vulkan
	cargo test --workspace

lint:
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings

bench:
	cargo bench --workspace
