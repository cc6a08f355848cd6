"""A build for an older baseline (the cluster preset, -march=x86-64-v3) must run on a CPU without AVX-512 and still
take the AVX-512 kernels where the CPU has them (common/nn/kernels/avx512_target.h).

Checked on the build's own files:
  - no function outside the kernels' namespaces holds an AVX-512 instruction (rcac-train, disassembled), and no
    mergeable (weak) function of a kernel object does — the linker may hand such a copy to any caller;
  - under qemu-user with a Haswell CPU (AVX2, no AVX-512): rcac-cpu-check accepts the build, a tiny fp32 pixel run
    finishes, precision bf16 is refused naming the CPU, the fp32 conv tests pass;
  - on this machine, where it has AVX-512, the same build runs the direct kernels.
Skipped (exit 77) in a build whose baseline already has AVX-512 (-march=native on this machine): there every
function may use it; skipped too where a check could not run (no qemu-user, or a CPU without AVX-512), after the
others passed.

usage: portable_build_test.py BIN_DIR TEST_DIR OBJECT...
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

BIN, TESTS, OBJECTS = sys.argv[1], sys.argv[2], sys.argv[3:]
SKIP = 77
# An AVX-512 instruction: EVEX-encoded (first byte 0x62 after any segment or address-size prefix — in 64-bit mode
# nothing else starts so), or one on the opmask or AMX tile registers (VEX-encoded kmov…, tileload…).
PREFIXES = {"26", "2e", "36", "3e", "64", "65", "67"}
OPMASK = re.compile(r"%k[0-7]\b|%tmm[0-7]\b")


def is_avx512(raw_bytes, text):
    b = raw_bytes.split()
    while b and b[0] in PREFIXES:
        b = b[1:]
    return (bool(b) and b[0] == "62") or bool(OPMASK.search(text))


# The kernels' namespaces rcac::nn::avx512 and rcac::nn::bf16 as mangled names begin (a local entity or lambda of
# theirs: _ZZN…; an OpenMP region outlined from one of their functions keeps its name).
KERNEL_PREFIXES = ("_ZN4rcac2nn6avx512", "_ZN4rcac2nn4bf16", "_ZZN4rcac2nn6avx512", "_ZZN4rcac2nn4bf16")


def needs():
    with open(os.path.join(BIN, "cpu-needs.txt")) as f:
        for line in f:
            if line.startswith("needs:"):
                return line.split()[1:]
    raise AssertionError("cpu-needs.txt has no needs: line")


def functions_with_avx512(path):
    """{mangled function name: its first AVX-512 instruction} of one object or executable."""
    out = subprocess.run(["objdump", "-d", "--insn-width=16", path], capture_output=True, text=True,
                         check=True).stdout
    found, name = {}, None
    for line in out.splitlines():
        m = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if m:
            name = m.group(1)
            continue
        parts = line.split("\t")
        if name and name not in found and len(parts) >= 3 and is_avx512(parts[1], parts[2]):
            found[name] = parts[2].strip()
    return found


def demangled(name):
    return subprocess.run(["c++filt", name], capture_output=True, text=True).stdout.strip()


def weak_functions(obj):
    out = subprocess.run(["nm", "--defined-only", obj], capture_output=True, text=True, check=True).stdout
    return {parts[2] for parts in (l.split() for l in out.splitlines()) if len(parts) == 3 and parts[1] in "WVu"}


def qemu():
    return shutil.which("qemu-x86_64") or shutil.which("qemu-x86_64-static")


class Baseline(unittest.TestCase):
    def test_only_the_kernels_hold_avx512_instructions(self):
        # Every program a run starts (rcac-bench's peak loops are compiled apart, for the bench alone).
        for prog in ("rcac-train", "rcac-launch", "rcac-learner", "rcac-actor", "rcac-inspect", "rcac-rollout",
                     "rcac-cpu-check"):
            found = functions_with_avx512(os.path.join(BIN, prog))
            if prog in ("rcac-train", "rcac-learner"):
                self.assertGreater(len(found), 10, f"{prog}: no kernel holds AVX-512 code: were the regions compiled?")
            bad = {demangled(n): i for n, i in found.items() if not n.startswith(KERNEL_PREFIXES)}
            self.assertEqual(bad, {}, f"{prog}: functions outside the kernels with AVX-512 instructions")

    def test_no_mergeable_function_of_a_kernel_object_is_avx512_code(self):
        kernels = [o for o in OBJECTS if "/nn/kernels/" in o]
        self.assertGreaterEqual(len(kernels), 5, OBJECTS)
        bad = {}
        for obj in kernels:
            weak = weak_functions(obj)
            for name, insn in functions_with_avx512(obj).items():
                if name in weak:
                    bad[f"{os.path.basename(obj)}: {demangled(name)}"] = insn
        self.assertEqual(bad, {}, "weak (mergeable) AVX-512 functions: include their header before the region")


class OnAnAvx2Cpu(unittest.TestCase):
    """The build under qemu-user's Haswell model: AVX2 and FMA, no AVX-512."""

    def run_haswell(self, *args, timeout=900):
        return subprocess.run([qemu(), "-cpu", "Haswell"] + list(args), capture_output=True, text=True,
                              timeout=timeout)

    def setUp(self):
        if not qemu():
            self.skipTest("qemu-user is not installed (tools/setup.sh installs it)")

    def test_the_cpu_check_accepts_the_build(self):
        r = self.run_haswell(os.path.join(BIN, "rcac-cpu-check"), os.path.join(BIN, "cpu-needs.txt"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)

    def test_a_tiny_fp32_pixel_run_finishes_and_bf16_is_refused(self):
        # One 1 000-step episode of 50 agent steps (action_repeat 20), small networks: about a minute under TCG.
        with tempfile.TemporaryDirectory() as d:
            common = ["--task", "reacher_easy", "--quiet", "--set", "image_size=32", "--set", "num_env_steps=1000",
                      "--set", "action_repeat=20", "--set", "init_steps=40", "--set", "eval_every=100000",
                      "--set", "eval_episodes=1", "--set", "batch_size=4", "--set", "replay_capacity=1000",
                      "--set", "threads=1", "--set", "hidden_dim=32", "--set", "num_filters=8",
                      "--set", "feature_dim=16"]
            run = os.path.join(d, "fp32")
            r = self.run_haswell(os.path.join(BIN, "rcac-train"), *common, "--run-dir", run)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            with open(os.path.join(run, "eval.csv")) as f:
                rows = [line.split(",") for line in f.read().splitlines()[1:]]
            self.assertEqual([row[0] for row in rows], ["0", "1000"])  # the first evaluation and the final one
            with open(os.path.join(run, "train.log")) as f:
                self.assertIn("finished after 1000 env steps, 49 updates", f.read())
            with open(os.path.join(run, "config.yaml")) as f:
                self.assertIn("conv_kernel: gemm", f.read())  # what ran it: the portable path
            # A run that names an AVX-512 kernel (one started on an AVX-512 node) is refused here, naming the way on.
            r = self.run_haswell(os.path.join(BIN, "rcac-train"), *common, "--set", "conv_kernel=winograd",
                                 "--run-dir", os.path.join(d, "winograd"))
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn("--set conv_kernel=gemm", r.stdout + r.stderr)
            r = self.run_haswell(os.path.join(BIN, "rcac-train"), *common, "--set", "precision=bf16",
                                 "--run-dir", os.path.join(d, "bf16"))
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn("lacks them", r.stdout + r.stderr)

    def test_the_conv_layers_pass_their_checks(self):
        # The float layers on the portable path against the double ones; the direct-kernel tests skip themselves.
        r = self.run_haswell(os.path.join(TESTS, "common_nn_conv_direct_test"))
        self.assertEqual(r.returncode, 0, r.stdout[-3000:] + r.stderr[-2000:])
        self.assertIn("no AVX-512 kernels here", r.stdout)  # the kernel tests skip: the CPU has none


class OnThisCpu(unittest.TestCase):
    def test_the_direct_kernels_run_where_the_cpu_has_avx512(self):
        with open("/proc/cpuinfo") as f:
            flags = f.read().split()
        if not all(x in flags for x in ("avx512f", "avx512bw", "avx512dq", "avx512vl")):
            self.skipTest("this CPU has no AVX-512")
        # The kernels compiled in their regions, on this build: fp32 direct and Winograd, bf16 emulated and native.
        for t in ("common_nn_conv_direct_test", "common_nn_bf16_test", "common_nn_gemm_bf16_test"):
            r = subprocess.run([os.path.join(TESTS, t)], capture_output=True, text=True, timeout=900)
            self.assertEqual(r.returncode, 0, t + ": " + r.stdout[-3000:] + r.stderr[-2000:])
            if t == "common_nn_conv_direct_test":
                self.assertNotIn("SKIPPED", r.stdout)


if __name__ == "__main__":
    if "avx512f" in needs():
        print("this build's baseline has AVX-512 (-march with it): nothing to check", file=sys.stderr)
        sys.exit(SKIP)
    result = unittest.main(argv=[sys.argv[0], "-v"], exit=False).result
    if not result.wasSuccessful():
        sys.exit(1)
    # A check that could not run here (no qemu-user, no AVX-512 on this CPU) makes the whole test "skipped" in
    # ctest's summary, not "passed": the portable build was not shown to run on a CPU without AVX-512.
    for case, why in result.skipped:
        print(f"skipped: {case.id()}: {why}", file=sys.stderr)
    sys.exit(SKIP if result.skipped else 0)
