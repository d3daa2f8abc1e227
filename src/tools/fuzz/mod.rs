//! The hostile-input harness (`luz fuzz`): seeded, deterministic cases ([`cases`]) of mutated
//! scenes, meshes, MTLs, image headers and command lines, each run either through the library
//! in a worker process (many cases per process, each under `catch_unwind`) or as its own
//! `luz` process (exit codes, signals, OpenImageIO).
//!
//! Allowed outcomes, counted separately: exit 0 with a finite, non-negative image; exit 0
//! with a warning; exit 2 with a message naming the file and the field or value; exit 2 with
//! a memory estimate; and, where a case expects it, exit 3 (stopped, work saved) or 143 (a
//! second SIGTERM). Failures: a signal, a panic, a write outside the named output, a
//! non-finite or negative image, an unnamed error, a run past the watchdog (30 s of its own
//! CPU time, or 90 s of wall time), or an exit code the case does not allow.

pub mod cases;

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

use anyhow::{Context, Result};

pub use cases::{Case, Expect, Mode, Signal, generate};

/// The memory limit every case runs with (tests set it explicitly, never the machine's).
pub const MAX_MEMORY: &str = "2G";
/// CPU seconds a case may use (RLIMIT_CPU of its process).
pub const CPU_LIMIT_S: u64 = 30;
/// Wall seconds before a case counts as hung (blocked reads use no CPU).
pub const WALL_LIMIT_S: u64 = 90;

/// How one case ended.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Outcome {
    /// Exit 0 with a finite, non-negative image.
    Image,
    /// Exit 0 with a warning on stderr.
    Warning,
    /// Exit 2 with a message naming the file and the field or value.
    Refused,
    /// Exit 2 with a memory estimate.
    Memory,
    /// Exit 3 (or 143) where the case expects it, the work saved.
    Stopped,
    /// Anything else: what went wrong.
    Failure(String),
}

impl Outcome {
    pub fn label(&self) -> &str {
        match self {
            Outcome::Image => "exit 0, image",
            Outcome::Warning => "exit 0, warning",
            Outcome::Refused => "exit 2, named",
            Outcome::Memory => "exit 2, memory estimate",
            Outcome::Stopped => "exit 3/143, expected",
            Outcome::Failure(_) => "FAILURE",
        }
    }
    pub fn is_failure(&self) -> bool {
        matches!(self, Outcome::Failure(_))
    }
    /// The failure's kind (first word), for the table.
    pub fn failure_kind(&self) -> Option<&str> {
        match self {
            Outcome::Failure(s) => Some(s.split(':').next().unwrap_or(s)),
            _ => None,
        }
    }
}

/// A refusal is named when it mentions one of the case's files (or the flag it is about).
fn refusal(msg: &str, case: &Case) -> Outcome {
    if msg.contains("panicked") {
        return Outcome::Failure(format!("panic: {}", first_line(msg)));
    }
    if msg.contains("memory estimate") {
        return Outcome::Memory;
    }
    let names_file = case.files.iter().any(|(f, _)| {
        let name = Path::new(f)
            .file_name()
            .map(|n| n.to_string_lossy().into_owned());
        name.is_some_and(|n| msg.contains(&n))
    }) || case
        .args
        .iter()
        .any(|a| a.len() > 2 && !a.starts_with('-') && msg.contains(a.as_str()))
        || (case.scene.is_none() && msg.contains("--"))
        || msg.contains("'--")
        || msg.contains("/dev/zero")
        || msg.contains(".exr")
        || msg.contains(".toml");
    if names_file {
        Outcome::Refused
    } else {
        Outcome::Failure(format!("unnamed error: {}", first_line(msg)))
    }
}

fn first_line(s: &str) -> String {
    s.lines()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("")
        .chars()
        .take(300)
        .collect()
}

/// Pixels must be finite and non-negative.
fn check_pixels(px: &[[f32; 3]]) -> Option<String> {
    px.iter()
        .flatten()
        .find(|v| !(v.is_finite() && **v >= 0.0))
        .map(|v| format!("bad image: a pixel value {v}"))
}

/// Writes the case's files into `dir` (which must be empty).
pub fn write_case(case: &Case, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir.join("out"))?;
    for (name, bytes) in &case.files {
        let p = dir.join(name);
        if let Some(d) = p.parent() {
            std::fs::create_dir_all(d)?;
        }
        std::fs::write(&p, bytes).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

/// Files under `dir` that the case neither brought nor may write.
fn stray_files(case: &Case, dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            let rel = p
                .strip_prefix(dir)
                .unwrap_or(&p)
                .to_string_lossy()
                .into_owned();
            let known = case.files.iter().any(|(f, _)| *f == rel) || case.outputs.contains(&rel);
            if !known {
                found.push(rel);
            }
        }
    }
    // The case's own outputs dir (and anything luz is allowed to create below it) aside.
    found.sort();
    found
}

/// Runs a scene case through the library: load (with the case's overrides), render one
/// sample per pixel of at most an 8×8 window, check the image. Panics are caught.
pub fn run_in_process(case: &Case, dir: &Path) -> Outcome {
    let Some(scene) = &case.scene else {
        return Outcome::Failure("harness: in-process case without a scene".into());
    };
    let path = dir.join(scene);
    let overrides = case.overrides.clone();
    let run = std::panic::catch_unwind(move || -> Result<Option<String>, String> {
        let opts = crate::scene::LoadOptions {
            overrides,
            ..Default::default()
        };
        let scene = crate::scene::Scene::load(&path, &opts).map_err(|e| format!("{e:#}"))?;
        let (w, h) = (scene.camera.width, scene.camera.height);
        let settings = crate::render::RenderSettings {
            spp: 1,
            threads: 1,
            crop: Some([0, 0, w.min(8), h.min(8)]),
            ..Default::default()
        };
        let r = crate::render::render(&scene, &settings).map_err(|e| format!("{e:#}"))?;
        Ok(check_pixels(&r.film.image()))
    });
    match run {
        Ok(Ok(None)) => Outcome::Image,
        Ok(Ok(Some(bad))) => Outcome::Failure(bad),
        Ok(Err(msg)) => refusal(&msg, case),
        Err(p) => {
            let msg = p
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Outcome::Failure(format!("panic: {}", first_line(&msg)))
        }
    }
}

/// Runs a case as its own process of `bin` in `dir` (RLIMIT_CPU of [`CPU_LIMIT_S`], a wall
/// watchdog of [`WALL_LIMIT_S`], RLIMIT_AS of 16 GiB so a runaway allocation fails instead of
/// growing towards the OOM killer) and classifies its exit. `legacy`: the binary predates
/// `--max-memory`.
pub fn run_subprocess(bin: &Path, case: &Case, dir: &Path, legacy: bool) -> Outcome {
    let mut args = Vec::new();
    for a in &case.args {
        if a == "{MAXMEM}" {
            if !legacy {
                args.push("--max-memory".to_string());
                args.push(MAX_MEMORY.to_string());
            }
        } else {
            args.push(a.clone());
        }
    }
    let mut cmd = Command::new(bin);
    cmd.args(&args)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    limit_child(&mut cmd);
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => return Outcome::Failure(format!("harness: cannot run {}: {e}", bin.display())),
    };
    let stderr = child.stderr.take().expect("piped");
    let reader = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = std::io::Read::read_to_string(&mut BufReader::new(stderr), &mut s);
        s
    });
    let start = Instant::now();
    let mut sent = 0;
    let status = loop {
        match child.try_wait() {
            Ok(Some(s)) => break Some(s),
            Ok(None) => {}
            Err(_) => break None,
        }
        let t = start.elapsed();
        let wants = match case.signal {
            Signal::None => 0,
            Signal::TermOnce => 1,
            Signal::TermTwice => 2,
        };
        // 300 ms apart: a second SIGTERM sent while the first is still pending would merge
        // with it (standard signals do not queue).
        if sent < wants && t > Duration::from_millis(700 + 300 * sent as u64) {
            crate::sys::terminate(&child);
            sent += 1;
        }
        if t > Duration::from_secs(WALL_LIMIT_S) {
            let _ = child.kill();
            let _ = child.wait();
            let _ = reader.join();
            return Outcome::Failure(format!("hang: no exit after {WALL_LIMIT_S} s wall"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = reader.join().unwrap_or_default();
    let Some(status) = status else {
        return Outcome::Failure("harness: wait failed".into());
    };
    classify(case, dir, status, &err)
}

fn classify(case: &Case, dir: &Path, status: std::process::ExitStatus, err: &str) -> Outcome {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        if sig == libc::SIGXCPU {
            return Outcome::Failure(format!("hang: over {CPU_LIMIT_S} s of CPU (SIGXCPU)"));
        }
        return Outcome::Failure(format!("signal: {sig} ({})", first_line(err)));
    }
    if err.contains("panicked") {
        return Outcome::Failure(format!("panic: {}", first_line(err)));
    }
    for (f, bytes) in &case.files {
        if std::fs::read(dir.join(f)).ok().as_deref() != Some(bytes.as_slice()) {
            return Outcome::Failure(format!("clobbered input: {f} changed"));
        }
    }
    let stray = stray_files(case, dir);
    if !stray.is_empty() {
        return Outcome::Failure(format!("stray write: {}", stray.join(", ")));
    }
    let code = status.code().unwrap_or(-1);
    match (code, case.expect) {
        (0, Expect::Any) => exit_zero(case, dir, err),
        (2, _) => refusal(err, case),
        // Two SIGTERMs the kernel delivers as one (standard signals do not queue, and a
        // loaded machine may not run the process between them) are one stop: exit 3.
        (3, Expect::Stopped | Expect::Forced) | (143, Expect::Forced) => {
            if case.outputs.iter().any(|o| dir.join(o).exists()) || case.expect == Expect::Forced {
                Outcome::Stopped
            } else {
                Outcome::Failure("lost work: stopped without writing its output".into())
            }
        }
        (c, e) => Outcome::Failure(format!(
            "exit code: {c} where {e:?} was allowed ({})",
            first_line(err)
        )),
    }
}

/// Exit 0: every EXR the case wrote must be finite and non-negative.
fn exit_zero(case: &Case, dir: &Path, err: &str) -> Outcome {
    for o in &case.outputs {
        let p = dir.join(o);
        if o.ends_with(".exr") && p.exists() {
            match crate::output::read_exr(&p) {
                Ok((img, _)) => {
                    if let Some(bad) = check_pixels(&img.pixels) {
                        return Outcome::Failure(bad);
                    }
                }
                Err(e) => {
                    // A part file has no plain RGB layer: read it as a part.
                    if crate::tools::parts::read_part(&p).is_err() {
                        return Outcome::Failure(format!(
                            "bad image: unreadable output {o}: {e:#}"
                        ));
                    }
                }
            }
        }
    }
    if err.contains("warning") {
        Outcome::Warning
    } else {
        Outcome::Image
    }
}

/// RLIMIT_CPU and RLIMIT_AS for a case's process.
fn limit_child(cmd: &mut Command) {
    crate::sys::limit_child(cmd, Some(CPU_LIMIT_S), CHILD_MEMORY_BYTES);
}

/// The address-space limit of every child: far above what a case may use, low enough that
/// a runaway allocation fails instead of swapping the machine.
const CHILD_MEMORY_BYTES: u64 = 16 << 30;

/// Options of a harness run.
#[derive(Clone, Debug)]
pub struct Options {
    pub cases: u64,
    pub seed: u64,
    /// Parallel jobs (each with its own in-process worker).
    pub jobs: usize,
    /// The binary of the subprocess cases, and of the workers.
    pub luz: PathBuf,
    /// Run every case as a subprocess of `luz` (for a binary without `fuzz`, e.g. an old
    /// commit), and omit `--max-memory` if `legacy`.
    pub all_subprocess: bool,
    pub legacy: bool,
    /// Root folder of the case folders (each removed after its case).
    pub root: PathBuf,
    /// Keep the folders of failing cases.
    pub keep_failures: bool,
}

/// The result of a run: each case's outcome, and the table.
pub struct Report {
    pub outcomes: Vec<(Case, Outcome)>,
    pub seconds: f64,
}

impl Report {
    pub fn failures(&self) -> Vec<&(Case, Outcome)> {
        self.outcomes
            .iter()
            .filter(|(_, o)| o.is_failure())
            .collect()
    }

    /// Outcome counts by class, then by failure kind.
    pub fn table(&self) -> String {
        let labels = [
            "exit 0, image",
            "exit 0, warning",
            "exit 2, named",
            "exit 2, memory estimate",
            "exit 3/143, expected",
            "FAILURE",
        ];
        let mut rows: BTreeMap<&str, [u64; 6]> = BTreeMap::new();
        let mut kinds: BTreeMap<String, u64> = BTreeMap::new();
        for (c, o) in &self.outcomes {
            let i = labels
                .iter()
                .position(|l| *l == o.label())
                .expect("known label");
            rows.entry(c.class).or_default()[i] += 1;
            if let Some(k) = o.failure_kind() {
                *kinds.entry(k.to_string()).or_default() += 1;
            }
        }
        let mut s = format!(
            "{:<12} {:>6} {:>14} {:>15} {:>13} {:>23} {:>20} {:>8}\n",
            "class", "cases", labels[0], labels[1], labels[2], labels[3], labels[4], "FAILURE"
        );
        let mut total = [0u64; 6];
        for (class, r) in &rows {
            for (t, v) in total.iter_mut().zip(r) {
                *t += v;
            }
            s += &row(class, r);
        }
        s += &row("total", &total);
        s += &format!(
            "failures by kind: signal {}, panic {}, hang {}, bad image {}, stray write {}, other {}\n",
            kinds.get("signal").unwrap_or(&0),
            kinds.get("panic").unwrap_or(&0),
            kinds.get("hang").unwrap_or(&0),
            kinds.get("bad image").unwrap_or(&0),
            kinds.get("stray write").unwrap_or(&0),
            kinds
                .iter()
                .filter(
                    |(k, _)| !["signal", "panic", "hang", "bad image", "stray write"]
                        .contains(&k.as_str())
                )
                .map(|(_, v)| v)
                .sum::<u64>()
        );
        s
    }
}

fn row(class: &str, r: &[u64; 6]) -> String {
    format!(
        "{:<12} {:>6} {:>14} {:>15} {:>13} {:>23} {:>20} {:>8}\n",
        class,
        r.iter().sum::<u64>(),
        r[0],
        r[1],
        r[2],
        r[3],
        r[4],
        r[5]
    )
}

/// One in-process worker (`luz fuzz --worker`): reads case ids on stdin and answers one line
/// per case on stdout.
struct Worker {
    child: Child,
    lines: mpsc::Receiver<String>,
}

impl Worker {
    fn spawn(opts: &Options) -> Result<Worker> {
        let mut cmd = Command::new(&opts.luz);
        cmd.args([
            "fuzz",
            "--worker",
            "--seed",
            &opts.seed.to_string(),
            "--root",
            &opts.root.display().to_string(),
            "--max-memory",
            MAX_MEMORY,
        ])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::null());
        limit_child_memory(&mut cmd);
        let mut child = cmd.spawn().context("starting a fuzz worker")?;
        let out = child.stdout.take().expect("piped");
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for l in BufReader::new(out).lines().map_while(Result::ok) {
                if tx.send(l).is_err() {
                    break;
                }
            }
        });
        Ok(Worker { child, lines: rx })
    }

    /// Runs case `id`; `None` when the worker died or hung on it (it is then killed).
    fn run(&mut self, id: u64) -> Result<Outcome, String> {
        let stdin = self.child.stdin.as_mut().expect("piped");
        if writeln!(stdin, "{id}").and_then(|_| stdin.flush()).is_err() {
            return Err(self.died());
        }
        match self.lines.recv_timeout(Duration::from_secs(WALL_LIMIT_S)) {
            Ok(line) => Ok(decode(&line)),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let _ = self.child.kill();
                let _ = self.child.wait();
                Err(format!("hang: no answer after {WALL_LIMIT_S} s"))
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => Err(self.died()),
        }
    }

    fn died(&mut self) -> String {
        use std::os::unix::process::ExitStatusExt;
        match self.child.wait() {
            Ok(s) if s.signal() == Some(libc::SIGXCPU) => "hang: worker over its CPU limit".into(),
            Ok(s) => match s.signal() {
                Some(sig) => format!("signal: {sig} (worker killed)"),
                None => format!("exit code: worker exited with {:?}", s.code()),
            },
            Err(e) => format!("harness: {e}"),
        }
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Workers get RLIMIT_AS only (their CPU time spans many cases; the wall watchdog guards each).
fn limit_child_memory(cmd: &mut Command) {
    crate::sys::limit_child(cmd, None, CHILD_MEMORY_BYTES);
}

fn encode(o: &Outcome) -> String {
    match o {
        Outcome::Image => "image".into(),
        Outcome::Warning => "warning".into(),
        Outcome::Refused => "refused".into(),
        Outcome::Memory => "memory".into(),
        Outcome::Stopped => "stopped".into(),
        Outcome::Failure(s) => format!("failure\t{}", s.replace(['\n', '\t'], " ")),
    }
}

fn decode(line: &str) -> Outcome {
    let (k, rest) = line.split_once('\t').unwrap_or((line, ""));
    match k {
        "image" => Outcome::Image,
        "warning" => Outcome::Warning,
        "refused" => Outcome::Refused,
        "memory" => Outcome::Memory,
        "stopped" => Outcome::Stopped,
        _ => Outcome::Failure(rest.to_string()),
    }
}

fn case_dir(root: &Path, id: u64) -> PathBuf {
    root.join(format!("case-{id:06}"))
}

/// The worker loop: for each id on stdin, build the case in its folder, run it through the
/// library, answer, clean up.
pub fn worker_main(seed: u64, root: &Path) -> Result<()> {
    let stdin = std::io::stdin();
    let mut out = std::io::stdout();
    // Panics are outcomes here: keep their messages off stderr.
    std::panic::set_hook(Box::new(|_| {}));
    for line in stdin.lock().lines() {
        let id: u64 = line?.trim().parse().context("case id")?;
        let case = generate(seed, id);
        let dir = case_dir(root, id);
        let _ = std::fs::remove_dir_all(&dir);
        let o = match write_case(&case, &dir) {
            Ok(()) => run_in_process(&case, &dir),
            Err(e) => Outcome::Failure(format!("harness: {e:#}")),
        };
        let _ = std::fs::remove_dir_all(&dir);
        writeln!(out, "{}", encode(&o))?;
        out.flush()?;
    }
    Ok(())
}

/// Runs cases `0..opts.cases` over `opts.jobs` threads; `progress` is called after each.
pub fn run(opts: &Options, progress: &(dyn Fn(u64, &Case, &Outcome) + Sync)) -> Result<Report> {
    std::fs::create_dir_all(&opts.root)?;
    let next = AtomicU64::new(0);
    let results = Arc::new(Mutex::new(Vec::new()));
    let start = Instant::now();
    std::thread::scope(|s| {
        for _ in 0..opts.jobs.max(1) {
            s.spawn(|| {
                let mut worker: Option<Worker> = None;
                loop {
                    let id = next.fetch_add(1, Ordering::Relaxed);
                    if id >= opts.cases {
                        break;
                    }
                    let case = generate(opts.seed, id);
                    let outcome = if case.mode == Mode::InProcess && !opts.all_subprocess {
                        if worker.is_none() {
                            worker = Worker::spawn(opts).ok();
                        }
                        match worker.as_mut().map(|w| w.run(id)) {
                            Some(Ok(o)) => o,
                            Some(Err(f)) => {
                                worker = None;
                                Outcome::Failure(f)
                            }
                            None => Outcome::Failure("harness: no worker".into()),
                        }
                    } else {
                        let dir = case_dir(&opts.root, id);
                        let _ = std::fs::remove_dir_all(&dir);
                        let o = match write_case(&case, &dir) {
                            Ok(()) => run_subprocess(&opts.luz, &case, &dir, opts.legacy),
                            Err(e) => Outcome::Failure(format!("harness: {e:#}")),
                        };
                        if !(o.is_failure() && opts.keep_failures) {
                            let _ = std::fs::remove_dir_all(&dir);
                        }
                        o
                    };
                    progress(id, &case, &outcome);
                    results.lock().expect("no poisoning").push((case, outcome));
                }
            });
        }
    });
    let mut outcomes = std::mem::take(&mut *results.lock().expect("no poisoning"));
    outcomes.sort_by_key(|(c, _)| c.id);
    Ok(Report {
        outcomes,
        seconds: start.elapsed().as_secs_f64(),
    })
}
