//! The cluster recipe on a real scheduler: a single-node Slurm cluster started here (munge,
//! slurmctld, slurmd), `scripts/slurm/sweep.sbatch` submitted as an array job with
//! `sbatch --wait`, then `facetvis merge`; the merged files must equal an unsharded sweep,
//! values and parameters alike. A shard killed half-way leaves no file, `merge` names it, and
//! its resubmission completes the set.
//!
//! Needs root (it installs Debian's `slurm-wlm` and `munge` when absent and starts daemons), so
//! it is ignored by `make test` and run by `make slurm-test` (which CI runs). It stops only the
//! daemons it started, by their pids, and prints their logs when it fails. Every wait is
//! bounded.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

use facetvis::study::sweep::SweepRecord;

fn sh(cmd: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(cmd);
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output()
        .unwrap_or_else(|e| panic!("cannot run {cmd}: {e}"))
}

fn ok(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr)
}

/// The daemons this test started, their folder, and the cluster's config.
struct Cluster {
    dir: tempfile::TempDir,
    conf: PathBuf,
    pids: Vec<(String, PathBuf)>,
}

impl Cluster {
    fn start() -> Cluster {
        if sh("id", &["-u"], &[]).stdout != b"0\n" {
            panic!("the Slurm test needs root (run it with `make slurm-test` as root)");
        }
        if sh(
            "sh",
            &["-c", "command -v slurmctld && command -v munged"],
            &[],
        )
        .status
        .code()
            != Some(0)
        {
            let o = sh(
                "sh",
                &[
                    "-c",
                    "timeout 120 apt-get update -qq && DEBIAN_FRONTEND=noninteractive timeout 600 apt-get install -y -qq slurm-wlm munge",
                ],
                &[],
            );
            assert!(
                o.status.success(),
                "installing slurm-wlm and munge failed:\n{}",
                ok(&o)
            );
        }
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path().to_path_buf();
        let d = d.as_path();
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir_all(d.join(sub)).unwrap();
        }
        let mut c = Cluster {
            conf: d.join("slurm.conf"),
            dir,
            pids: vec![],
        };
        // munge: a key if there is none, and a daemon of our own unless one runs already.
        if !Path::new("/etc/munge/munge.key").exists() {
            let o = sh(
                "sh",
                &["-c", "dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null && chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key"],
                &[],
            );
            assert!(o.status.success(), "cannot write a munge key: {}", ok(&o));
        }
        let munge_alive = sh("sh", &["-c", "munge -n | unmunge >/dev/null"], &[])
            .status
            .success();
        if !munge_alive {
            // Debian's layout: the socket and pid under /run/munge, the log under /var/log.
            let o = sh(
                "sh",
                &["-c", "mkdir -p /run/munge /var/log/munge /var/lib/munge && chown munge:munge /run/munge /var/log/munge /var/lib/munge && runuser -u munge -- munged"],
                &[],
            );
            c.pids
                .push(("munged".into(), PathBuf::from("/run/munge/munged.pid")));
            if !o.status.success() {
                c.fail(&format!("munged did not start: {}", ok(&o)));
            }
            c.wait_for("munge", || {
                sh("sh", &["-c", "munge -n | unmunge >/dev/null"], &[])
                    .status
                    .success()
            });
        }
        let host = String::from_utf8(sh("hostname", &["-s"], &[]).stdout)
            .unwrap()
            .trim()
            .to_string();
        let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
        let p = |s: &str| d.join(s).display().to_string();
        let conf = format!(
            "ClusterName=facetvis-test\nSlurmctldHost={host}\nSlurmUser=root\nSlurmdUser=root\n\
             AuthType=auth/munge\nProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n\
             SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\nMpiDefault=none\n\
             ReturnToService=2\nSchedulerType=sched/builtin\nJobCompType=jobcomp/none\n\
             AccountingStorageType=accounting_storage/none\nJobAcctGatherType=jobacct_gather/none\n\
             SlurmctldPort=16817\nSlurmdPort=16818\n\
             StateSaveLocation={}\nSlurmdSpoolDir={}\nSlurmctldPidFile={}\nSlurmdPidFile={}\n\
             SlurmctldLogFile={}\nSlurmdLogFile={}\n\
             NodeName={host} CPUs={cpus} State=UNKNOWN\n\
             PartitionName=test Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            p("state"),
            p("spool"),
            p("log/slurmctld.pid"),
            p("log/slurmd.pid"),
            p("log/slurmctld.log"),
            p("log/slurmd.log"),
        );
        std::fs::write(&c.conf, conf).unwrap();
        let conf = c.conf.to_str().unwrap().to_string();
        for (daemon, pid) in [
            ("slurmctld", "log/slurmctld.pid"),
            ("slurmd", "log/slurmd.pid"),
        ] {
            let o = sh(daemon, &["-f", &conf], &[]);
            c.pids.push((daemon.into(), d.join(pid)));
            if !o.status.success() {
                c.fail(&format!("{daemon} did not start: {}", ok(&o)));
            }
        }
        c.wait_for("the node to be idle", || {
            let o = sh("sinfo", &["-h", "-o", "%T"], &[("SLURM_CONF", &conf)]);
            String::from_utf8_lossy(&o.stdout).trim() == "idle"
        });
        c
    }

    fn env(&self) -> (&'static str, String) {
        ("SLURM_CONF", self.conf.display().to_string())
    }

    /// Waits up to 60 s for `ready`, or fails with the logs.
    fn wait_for(&self, what: &str, mut ready: impl FnMut() -> bool) {
        let t0 = Instant::now();
        while !ready() {
            if t0.elapsed() > Duration::from_secs(60) {
                self.fail(&format!("timed out after 60 s waiting for {what}"));
            }
            std::thread::sleep(Duration::from_millis(250));
        }
    }

    /// Fails the test with the daemons' logs.
    fn fail(&self, msg: &str) -> ! {
        let logs = [
            self.dir.path().join("log/slurmctld.log"),
            self.dir.path().join("log/slurmd.log"),
            PathBuf::from("/var/log/munge/munged.log"),
        ];
        for log in logs {
            if let Ok(t) = std::fs::read_to_string(&log) {
                eprintln!("----- {} -----\n{t}", log.display());
            }
        }
        panic!("{msg}");
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Only what this test started, by pid, in reverse order.
        for (name, pidfile) in self.pids.iter().rev() {
            if let Ok(pid) = std::fs::read_to_string(pidfile) {
                let pid = pid.trim();
                let _ = sh("kill", &[pid], &[]);
                let t0 = Instant::now();
                while sh("kill", &["-0", pid], &[]).status.success()
                    && t0.elapsed() < Duration::from_secs(15)
                {
                    std::thread::sleep(Duration::from_millis(100));
                }
                if sh("kill", &["-0", pid], &[]).status.success() {
                    eprintln!("{name} ({pid}) did not stop; killing it");
                    let _ = sh("kill", &["-9", pid], &[]);
                }
            }
        }
    }
}

const THETA: &str = "0:80:10";
const PHI: &str = "0,45,90";
const SURFACE: &str = "gaussian:n=48,alpha=0.5,corr=0.1,seed=2";

/// A record's parameters and values, without the timings (which differ run to run).
fn comparable(mut r: SweepRecord) -> SweepRecord {
    for row in &mut r.rows {
        row.seconds = 0.0;
    }
    r
}

fn read(dir: &Path) -> SweepRecord {
    serde_json::from_slice(&std::fs::read(dir.join("sweep.json")).unwrap()).unwrap()
}

#[test]
#[ignore = "needs root and a Slurm install: run with `make slurm-test`"]
fn an_array_job_merges_into_the_unsharded_sweep_and_a_killed_shard_reruns() {
    let c = Cluster::start();
    let work = c.dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    let bin = env!("CARGO_BIN_EXE_facetvis");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/slurm/sweep.sbatch");
    let out = work.join("sweep");
    let (k, v) = c.env();
    let job_env = |extra: &[(&'static str, String)]| {
        let mut e: Vec<(&str, String)> = vec![
            (k, v.clone()),
            ("FACETVIS", bin.to_string()),
            ("SURFACE", SURFACE.into()),
            ("THETA", THETA.into()),
            ("PHI", PHI.into()),
            ("METHOD", "exact".into()),
            ("OUT", out.display().to_string()),
            ("NODEVICE_SELECT", "1".into()),
        ];
        e.extend_from_slice(extra);
        e
    };
    let run = |args: &[&str], env: &[(&str, String)]| {
        let e: Vec<(&str, &str)> = env.iter().map(|(a, b)| (*a, b.as_str())).collect();
        let mut c2 = Command::new(args[0]);
        c2.args(&args[1..]).current_dir(&work);
        for (a, b) in e {
            c2.env(a, b);
        }
        c2.output().unwrap()
    };

    // 1. The array job, waited for (bounded by timeout), then merge.
    let o = run(
        &[
            "timeout",
            "300",
            "sbatch",
            "--wait",
            "--array=0-3",
            script.to_str().unwrap(),
        ],
        &job_env(&[]),
    );
    if !o.status.success() {
        c.fail(&format!("sbatch --wait failed: {}", ok(&o)));
    }
    for i in 0..4 {
        assert!(
            out.join(format!("shard-{i}-of-4.json")).is_file(),
            "shard {i} wrote nothing"
        );
    }
    let o = sh(bin, &["merge", out.to_str().unwrap()], &[]);
    assert!(o.status.success(), "merge: {}", ok(&o));
    let whole = work.join("whole");
    let o = sh(
        bin,
        &[
            "sweep",
            SURFACE,
            "--theta",
            THETA,
            "--phi",
            PHI,
            "--method",
            "exact",
            "--periodic",
            "--out",
            whole.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "unsharded sweep: {}", ok(&o));
    assert_eq!(
        comparable(read(&out)),
        comparable(read(&whole)),
        "merged ≠ unsharded"
    );
    let csv = |d: &Path| {
        let t = std::fs::read_to_string(d.join("sweep.csv")).unwrap();
        // Drop the seconds column (timings).
        let head: Vec<&str> = t.lines().next().unwrap().split(',').collect();
        let sec = head.iter().position(|h| *h == "seconds").unwrap();
        t.lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(sec);
                f.join(",")
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(csv(&out), csv(&whole), "merged CSV ≠ unsharded CSV");

    // 2. A shard killed half-way: a long shard 1 of 4 is cancelled while running.
    let killed = work.join("killed");
    let long = |extra: Vec<(&'static str, String)>| {
        let mut e = job_env(&extra);
        e.retain(|(a, _)| *a != "OUT" && *a != "SURFACE" && *a != "THETA");
        e.push(("OUT", killed.display().to_string()));
        e.push((
            "SURFACE",
            "gaussian:n=256,alpha=0.5,corr=0.05,seed=4".into(),
        ));
        e.push(("THETA", "0:85:1".into()));
        e
    };
    for (array, wait) in [("0,2,3", true), ("1", false)] {
        let mut args = vec!["timeout", "300", "sbatch"];
        if wait {
            args.push("--wait");
        }
        let a = format!("--array={array}");
        args.push(&a);
        args.push(script.to_str().unwrap());
        let o = run(&args, &long(vec![("SHARDS", "4".into())]));
        if !o.status.success() {
            c.fail(&format!("sbatch {array}: {}", ok(&o)));
        }
        if !wait {
            let id = String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .last()
                .unwrap()
                .to_string();
            c.wait_for("shard 1 to run", || {
                let o = sh("squeue", &["-h", "-j", &id, "-o", "%T"], &[c.env_ref()]);
                String::from_utf8_lossy(&o.stdout).contains("RUNNING")
            });
            std::thread::sleep(Duration::from_secs(2));
            let o = sh("scancel", &[&id], &[c.env_ref()]);
            assert!(o.status.success(), "scancel: {}", ok(&o));
            c.wait_for("shard 1 to end", || {
                let o = sh("squeue", &["-h", "-j", &id], &[c.env_ref()]);
                String::from_utf8_lossy(&o.stdout).trim().is_empty()
            });
        }
    }
    // Nothing half-written: three shard files and nothing else in the folder.
    let mut names: Vec<String> = std::fs::read_dir(&killed)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "shard-0-of-4.json",
            "shard-2-of-4.json",
            "shard-3-of-4.json"
        ]
    );
    let o = sh(bin, &["merge", killed.to_str().unwrap()], &[]);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("missing shard 1") && err.contains("SHARDS=4 sbatch --array=1"),
        "{err}"
    );
    // The resubmission the message asks for completes the set.
    let o = run(
        &[
            "timeout",
            "300",
            "sbatch",
            "--wait",
            "--array=1",
            script.to_str().unwrap(),
        ],
        &long(vec![("SHARDS", "4".into())]),
    );
    if !o.status.success() {
        c.fail(&format!("resubmitting shard 1: {}", ok(&o)));
    }
    let o = sh(bin, &["merge", killed.to_str().unwrap()], &[]);
    assert!(o.status.success(), "merge after the rerun: {}", ok(&o));
    assert_eq!(read(&killed).rows.len(), 86 * 3);
}

impl Cluster {
    fn env_ref(&self) -> (&str, &str) {
        ("SLURM_CONF", self.conf.to_str().unwrap())
    }
}
