#!/usr/bin/env python3
"""A batch through a real Slurm cluster (docs/scale.md): this test starts a single-node cluster on
localhost (Debian's munge and slurm-wlm: munged, slurmctld and slurmd, each with its own files in
WORK_DIR, on free ports), submits a small sweep, the paper's experiments and the benchmark (`hil score`, 2 seeds) as array
jobs with `hil ... --slurm`, and checks that the merged tables (score.json, score.md, score.html)
equal the local -j 1 and -j 2 runs bit for bit.
It stops the cluster however it ends. Needs root (slurmd runs the jobs as their user) and the
packages: exit 77 (SKIPPED) without them.

usage: test_slurm.py HIL_BINARY SOURCE_DIR WORK_DIR
"""
import os
import shutil
import socket
import subprocess
import sys
import time

from checklist import check, report


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def read(path, mode="r"):
    with open(path, mode) as f:
        return f.read()


class Cluster:
    """munged + slurmctld + slurmd on localhost, all state under `root`."""

    def __init__(self, root):
        self.root = root
        self.env = dict(os.environ, SLURM_CONF=os.path.join(root, "slurm.conf"))
        self.pids = []

    def start(self):
        r = self.root
        for d in ("munge", "state", "spool", "log"):
            os.makedirs(os.path.join(r, d), exist_ok=True)
        os.chmod(os.path.join(r, "munge"), 0o711)
        key = os.path.join(r, "munge", "munge.key")
        subprocess.run(["mungekey", "--create", "--keyfile", key, "--bits", "1024"], check=True)
        self.sock = os.path.join(r, "munge", "munge.socket")
        # -f: munged runs as root here (a test cluster; a real one has a munge user).
        subprocess.run(["munged", "-f", "--socket", self.sock, "--key-file", key,
                        "--log-file", os.path.join(r, "log", "munged.log"),
                        "--pid-file", os.path.join(r, "munge", "munged.pid"),
                        "--seed-file", os.path.join(r, "munge", "munged.seed")], check=True)
        host = socket.gethostname().split(".")[0]
        conf = f"""# A single-node test cluster (test_slurm.py)
ClusterName=hiltest
SlurmctldHost={host}(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort={free_port()}
SlurmdPort={free_port()}
AuthType=auth/munge
AuthInfo=socket={self.sock}
CredType=cred/munge
StateSaveLocation={r}/state
SlurmdSpoolDir={r}/spool
SlurmctldPidFile={r}/slurmctld.pid
SlurmdPidFile={r}/slurmd.pid
SlurmctldLogFile={r}/log/slurmctld.log
SlurmdLogFile={r}/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=hilnode NodeHostname={host} NodeAddr=127.0.0.1 CPUs={os.cpu_count()} State=UNKNOWN
PartitionName=hil Nodes=ALL Default=YES MaxTime=INFINITE State=UP
"""
        with open(self.env["SLURM_CONF"], "w") as f:
            f.write(conf)
        subprocess.run(["slurmctld", "-i", "-f", self.env["SLURM_CONF"]], check=True, env=self.env)
        subprocess.run(["slurmd", "-N", "hilnode", "-f", self.env["SLURM_CONF"]], check=True, env=self.env)
        t0 = time.time()
        while time.time() - t0 < 60:
            p = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, env=self.env)
            if p.returncode == 0 and p.stdout.strip() in ("idle", "mixed", "allocated"):
                return True
            time.sleep(0.5)
        return False

    def stop(self):
        for pidfile in ("slurmd.pid", "slurmctld.pid", os.path.join("munge", "munged.pid")):
            path = os.path.join(self.root, pidfile)
            try:
                pid = int(read(path).strip())
            except (OSError, ValueError):
                continue
            try:
                os.kill(pid, 15)
                for _ in range(100):
                    os.kill(pid, 0)
                    time.sleep(0.05)
                os.kill(pid, 9)
            except ProcessLookupError:
                pass

    def log_tail(self):
        out = ""
        for name in ("slurmctld.log", "slurmd.log"):
            try:
                out += f"--- {name}\n" + "".join(read(os.path.join(self.root, "log", name)).splitlines(True)[-15:])
            except OSError:
                pass
        return out


def main():
    hil, src, work = sys.argv[1], os.path.abspath(sys.argv[2]), os.path.abspath(sys.argv[3])
    missing = [p for p in ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "sinfo") if not shutil.which(p)]
    if missing or os.geteuid() != 0:
        print(f"SKIPPED: needs root and Debian's munge + slurm-wlm (missing: {' '.join(missing) or 'root'})")
        return 77
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    scen = os.path.join(src, "config", "scenarios")
    sweep = [hil, "sweep", "--controller", "smc", "--controller", "pid",
             "--scenario", os.path.join(scen, "paper_a_soil_pulse_30s.toml"),
             "--scenario", os.path.join(scen, "paper_b_target_pulse_30s.toml"),
             "--duration", "10", "--seeds", "3", "--set", "smc.boundary_layer_psi=0.15,0.25",
             "--progress", "none"]
    paper = [hil, "paper", "--duration", "6", "--seeds", "2", "--progress", "none", "--no-plots"]
    score = [hil, "score", "--controller", "pid", "--seeds", "2", "--progress", "none"]
    local = {}
    for name, cmd, files in (("sweep", sweep, ["sweep.txt", "sweep.json"]),
                             ("paper", paper, ["table.txt", "metrics.json", "a_smc_band.csv", "b_pid.csv"]),
                             ("score", score, ["score.json", "score.md", "score.html"])):
        for j in ("1", "2"):
            p = subprocess.run(cmd + ["--out", os.path.join(work, f"{name}-j{j}"), "-j", j],
                               capture_output=True, text=True, timeout=600)
            check(f"local {name} -j {j} exits 0", p.returncode == 0, p.stderr[-300:])
        local[name] = files

    cluster = Cluster(os.path.join(work, "cluster"))
    try:
        up = cluster.start()
        check("a single-node Slurm cluster starts on localhost (munged, slurmctld, slurmd)", up, cluster.log_tail())
        if up:
            # The sweep: submitted, waited for, merged by hil itself (in a folder with a space).
            out = os.path.join(work, "sweep on slurm")
            p = subprocess.run(sweep + ["--out", out, "--slurm", "--slurm-wait", "--slurm-shards", "5"],
                               capture_output=True, text=True, timeout=900, env=cluster.env)
            check("hil sweep --slurm --slurm-wait: 5 array tasks run and the table is merged (exit 0)",
                  p.returncode == 0 and "Slurm job" in p.stderr
                  and len([f for f in os.listdir(os.path.join(out, "slurm")) if f.startswith("task-")]) == 5,
                  p.stderr[-500:] + cluster.log_tail())
            for f in local["sweep"]:
                check(f"the Slurm sweep's {f} equals the local -j 1 and -j 2 ones, bit for bit",
                      os.path.exists(os.path.join(out, f))
                      and read(os.path.join(out, f), "rb") == read(os.path.join(work, "sweep-j1", f), "rb")
                      == read(os.path.join(work, "sweep-j2", f), "rb"))
            # The paper: submitted without waiting, then `hil merge` once the job has left the queue.
            out = os.path.join(work, "paper-slurm")
            pr = subprocess.run(paper + ["--out", out, "--slurm", "--slurm-cpus", "1", "--slurm-print"],
                                capture_output=True, text=True, timeout=300, env=cluster.env)
            early = subprocess.run([hil, "merge", out], capture_output=True, text=True, timeout=300)
            check("a merge before the job has run: exit 1, saying which runs have no result yet",
                  pr.returncode == 0 and early.returncode == 1 and "have no result yet" in early.stderr
                  and not os.path.exists(os.path.join(out, "table.txt")),
                  f"rc {pr.returncode}/{early.returncode}: " + (pr.stderr + early.stderr)[-300:])
            p = subprocess.run(paper + ["--out", out, "--slurm", "--slurm-cpus", "1"],
                               capture_output=True, text=True, timeout=300, env=cluster.env)
            job = p.stderr.split("Slurm job ")[1].split(":")[0] if "Slurm job " in p.stderr else ""
            check("hil paper --slurm submits an array job and says how to merge",
                  p.returncode == 0 and job and "hil merge" in p.stderr, p.stderr[-400:])
            t0 = time.time()
            while job and time.time() - t0 < 600:
                q = subprocess.run(["squeue", "-h", "-j", job], capture_output=True, text=True, env=cluster.env)
                if q.returncode == 0 and not q.stdout.strip():
                    break
                time.sleep(0.5)
            m = subprocess.run([hil, "merge", out], capture_output=True, text=True, timeout=300)
            check("hil merge after the job: exit 0, the table printed", m.returncode == 0 and "Experiment (a)" in m.stdout,
                  m.stderr[-400:] + cluster.log_tail())
            for f in local["paper"]:
                check(f"the Slurm paper's {f} equals the local -j 1 and -j 2 ones, bit for bit",
                      os.path.exists(os.path.join(out, f))
                      and read(os.path.join(out, f), "rb") == read(os.path.join(work, "paper-j1", f), "rb")
                      == read(os.path.join(work, "paper-j2", f), "rb"))
            # The benchmark: the same score.json bytes from 4 array tasks.
            out = os.path.join(work, "score-slurm")
            p = subprocess.run(score + ["--out", out, "--slurm", "--slurm-wait", "--slurm-shards", "4"],
                               capture_output=True, text=True, timeout=900, env=cluster.env)
            check("hil score --slurm --slurm-wait: 4 array tasks run and the scorecard is merged (exit 0)",
                  p.returncode == 0 and "reference_smc" in p.stdout, p.stderr[-500:] + cluster.log_tail())
            for f in local["score"]:
                check(f"the Slurm score's {f} equals the local -j 1 and -j 2 ones, bit for bit",
                      os.path.exists(os.path.join(out, f))
                      and read(os.path.join(out, f), "rb") == read(os.path.join(work, "score-j1", f), "rb")
                      == read(os.path.join(work, "score-j2", f), "rb"))
    finally:
        cluster.stop()

    return report()


if __name__ == "__main__":
    sys.exit(main())
