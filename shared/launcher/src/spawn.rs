//! Starting one node process: no shell, its own process group (Ctrl-C reaches only the
//! launcher, which stops nodes in order), killed if the launcher dies, output teed to a log
//! file and to the console with the node id in front.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::{BufRead, BufReader, Read, Write};
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};

/// How to start one node.
#[derive(Debug, Clone)]
pub struct NodeCommand {
    /// Node id (console prefix).
    pub id: String,
    /// Program to exec.
    pub program: PathBuf,
    /// All arguments.
    pub args: Vec<String>,
    /// Extra environment.
    pub env: BTreeMap<String, String>,
    /// Log file.
    pub log: PathBuf,
    /// Whether to echo output to the console.
    pub echo: bool,
    /// CPUs the process may run on (empty = any).
    pub cpus: Vec<usize>,
}

/// Starts the node; `note` is written to its log first (e.g. "restart 2").
pub fn spawn(cmd: &NodeCommand, note: &str) -> std::io::Result<Child> {
    let mut log = OpenOptions::new()
        .create(true)
        .append(true)
        .open(&cmd.log)?;
    writeln!(log, "--- gazeflow: {note} ---")?;
    let mut command = Command::new(&cmd.program);
    command
        .args(&cmd.args)
        .envs(&cmd.env)
        .env("PYTHONUNBUFFERED", "1")
        .env(gazeflow_log::PREFIXED_ENV, "1")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .process_group(0);
    let mut set: libc::cpu_set_t = empty_cpu_set();
    for &cpu in &cmd.cpus {
        // SAFETY: CPU_SET writes a bit inside `set`; indexes were checked against the machine.
        unsafe { libc::CPU_SET(cpu, &mut set) };
    }
    let pin = !cmd.cpus.is_empty();
    // SAFETY: the closure runs in the forked child before exec and only calls prctl and
    // sched_setaffinity on a set prepared before the fork, both async-signal-safe; it asks the
    // kernel to SIGTERM the node if the launcher dies and applies the node's CPU list.
    unsafe {
        command.pre_exec(move || {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            if pin && libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set) != 0
            {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    let mut child = command.spawn().map_err(|e| {
        std::io::Error::new(
            e.kind(),
            format!("cannot start `{}`: {e}", cmd.program.display()),
        )
    })?;
    let log = Arc::new(Mutex::new(log));
    if let Some(out) = child.stdout.take() {
        tee(out, log.clone(), cmd.id.clone(), cmd.echo, false);
    }
    if let Some(err) = child.stderr.take() {
        tee(err, log, cmd.id.clone(), cmd.echo, true);
    }
    Ok(child)
}

fn tee(
    stream: impl Read + Send + 'static,
    log: Arc<Mutex<File>>,
    id: String,
    echo: bool,
    is_err: bool,
) {
    std::thread::spawn(move || {
        let mut reader = BufReader::new(stream);
        let mut buf = Vec::new();
        while matches!(reader.read_until(b'\n', &mut buf), Ok(n) if n > 0) {
            let line = String::from_utf8_lossy(&buf);
            let line = line.trim_end_matches(['\n', '\r']);
            if let Ok(mut f) = log.lock() {
                let _ = writeln!(f, "{line}");
            }
            if echo {
                // A console that is gone loses the echo, not the node: the log file has it.
                if is_err {
                    let _ = writeln!(std::io::stderr().lock(), "{id:>12} | {line}");
                } else {
                    let _ = writeln!(std::io::stdout().lock(), "{id:>12} | {line}");
                }
            }
            buf.clear();
        }
    });
}

fn empty_cpu_set() -> libc::cpu_set_t {
    // SAFETY: cpu_set_t is a plain bit array; all zeroes is the empty set.
    unsafe { std::mem::zeroed() }
}

/// Sends `signal` to a node's process group (the node and anything it started).
pub fn signal(child: &Child, signal: libc::c_int) {
    // SAFETY: kill(2) on a process group we created; a stale id at worst returns ESRCH.
    unsafe { libc::kill(-(child.id() as libc::pid_t), signal) };
}

/// Text for an exit status: `exit 0`, `exit 3`, `signal 9 (SIGKILL)`.
pub fn describe_exit(status: &std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(c), _) => format!("exit {c}"),
        (None, Some(s)) => {
            let name = match s {
                libc::SIGKILL => "SIGKILL",
                libc::SIGTERM => "SIGTERM",
                libc::SIGINT => "SIGINT",
                libc::SIGSEGV => "SIGSEGV",
                libc::SIGABRT => "SIGABRT",
                _ => "",
            };
            format!("signal {s} {name}").trim_end().to_string()
        }
        _ => "unknown".into(),
    }
}

/// Whether `path` could be opened (used for clear errors about log folders).
pub fn ensure_dir(path: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(path)
}
