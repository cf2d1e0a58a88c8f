# QEMU's user-mode emulator, for the tests that run the native engine on older emulated x86-64 CPUs
# (tests/test_native_cpus.py: CPUs without AVX2 or FMA), installed only when missing.
if ! command -v qemu-x86_64 >/dev/null; then
	apt-get update -qq
	DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends qemu-user >/dev/null
fi
# From here on a missing emulator fails those tests instead of skipping them.
export EVONAV_REQUIRE_QEMU=1
