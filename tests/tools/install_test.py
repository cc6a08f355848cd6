# install_test.py — `cmake --install` into a temporary prefix, then the tools run from there as a user with only
# PREFIX/bin on the PATH would run them: every program answers --help, the binaries read their data from
# PREFIX/share/rcac (a default changed there shows in --print-config), the Python entry points find their modules
# through their links, and rcac-sweep finds rcac-train on the PATH. Never installs outside its temporary folder.
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

CMAKE, BUILD = sys.argv[1], sys.argv[2]


class Install(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp(prefix="rcac_install_test_")
        self.prefix = os.path.join(self.root, "prefix")
        clean = {k: v for k, v in os.environ.items() if k != "DESTDIR"}  # into the prefix itself, nowhere else
        r = subprocess.run([CMAKE, "--install", BUILD, "--prefix", self.prefix], capture_output=True, text=True,
                           env=clean)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        env = {k: v for k, v in os.environ.items() if k not in ("RCAC_HOME", "RCAC_BIN_DIR", "RCAC_TOOLS_DIR")}
        env["PATH"] = os.path.join(self.prefix, "bin") + ":/usr/bin:/bin"
        self.env = env

    def tearDown(self):
        shutil.rmtree(self.root)

    def run_tool(self, *argv):
        return subprocess.run(list(argv), capture_output=True, text=True, env=self.env, cwd=self.root, timeout=120)

    def test_every_program_runs_from_the_prefix(self):
        for tool in ("rcac-launch", "rcac-train", "rcac-inspect", "rcac-bench", "rcac-sweep", "rcac-plot",
                     "rcac-compare"):
            r = self.run_tool(tool, "--help")
            self.assertEqual(r.returncode, 0, f"{tool}: {r.stdout}{r.stderr}")
            self.assertTrue(os.path.isabs(shutil.which(tool, path=self.env["PATH"])), tool)
            self.assertTrue(shutil.which(tool, path=self.env["PATH"]).startswith(self.prefix), tool)
        # Each --help names the defaults a newcomer gets without the flag.
        for argv, default in ((("rcac-train", "--help"), "(default: rcac, configs/defaults.yaml's)"),
                              (("rcac-launch", "--help"), "(default: cartpole_swingup, configs/defaults.yaml's)"),
                              (("rcac-sweep", "--help"), "(default: 1)"),
                              (("rcac-plot", "--help"), "(default: rcac-plot.png)"),
                              (("rcac-inspect", "--help"), "=1"),
                              (("rcac-bench", "system", "--help"), "--seconds FLOAT=20")):
            r = self.run_tool(*argv)
            self.assertIn(default, " ".join(r.stdout.split()), argv)
        self.assertTrue(os.access(os.path.join(self.prefix, "bin", "rcac-mpirun"), os.X_OK))
        # The Slurm tasks' CPU check finds the build's needs in the prefix, and this machine passes it.
        r = subprocess.run([os.path.join(self.prefix, "bin", "rcac-cpu-check"),
                            os.path.join(self.prefix, "share", "rcac", "cpu-needs.txt")], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for child in ("rcac-learner", "rcac-actor"):  # rcac-launch starts them from beside itself
            self.assertTrue(os.access(os.path.join(self.prefix, "bin", child), os.X_OK), child)

    def test_the_binaries_read_the_prefixs_data_and_the_sweep_finds_them(self):
        defaults = os.path.join(self.prefix, "share", "rcac", "configs", "defaults.yaml")
        with open(defaults) as f:
            text = f.read()
        self.assertIn("\nseed: 1\n", text)
        with open(defaults, "w") as f:
            f.write(text.replace("\nseed: 1\n", "\nseed: 77\n"))
        r = self.run_tool("rcac-train", "--task", "reacher_hard", "--run-dir", "x", "--print-config")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("\nseed: 77 ", r.stdout)
        grid = os.path.join(self.prefix, "share", "rcac", "configs", "sweeps", "smoke.yaml")
        r = self.run_tool("rcac-sweep", grid, "--out", "smoke", "--dry-run")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn(os.path.join(self.prefix, "bin", "rcac-train") + " --task cartpole_swingup", r.stdout)
        # Called by its path with the prefix not on the PATH, the installed rcac-sweep still finds its own binaries.
        bare = dict(self.env, PATH="/usr/bin:/bin")
        r = subprocess.run([os.path.join(self.prefix, "bin", "rcac-sweep"), grid, "--out", "smoke2", "--dry-run"],
                           capture_output=True, text=True, env=bare, cwd=self.root, timeout=120)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn(os.path.join(self.prefix, "bin", "rcac-train") + " --task cartpole_swingup", r.stdout)


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
