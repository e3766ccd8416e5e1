//! Helpers shared by the command-line tests: run the `waiter` binary, read
//! its JSON, and a scratch directory per test process.
// Each test binary uses its own subset.
#![allow(dead_code)]

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// The compiled-in Panda's URDF and its limits file.
pub const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../robots/panda/panda.urdf");
pub const LIMITS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../robots/panda/limits.json"
);

/// What a run wrote on standard error.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Run the `waiter` binary with `args`.
pub fn waiter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_waiter"))
        .args(args)
        .output()
        .expect("runs the waiter binary")
}

/// Its standard output as JSON (panics with both streams otherwise).
pub fn json(output: &Output) -> Value {
    serde_json::from_slice(&output.stdout).unwrap_or_else(|e| {
        panic!(
            "{e}: {} / {}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        )
    })
}

/// Run `args`, require exit 0, and return the JSON it printed.
pub fn success_json(args: &[&str]) -> Value {
    let out = waiter(args);
    assert!(
        out.status.success(),
        "{args:?}: {} / {}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    json(&out)
}

/// A path in this test process's scratch directory.
pub fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("waiter-tests-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("creates the scratch directory");
    dir.join(name)
}

/// Run a whole command line, split at white space (no quoting).
pub fn run(line: &str) -> Output {
    waiter(&line.split_whitespace().collect::<Vec<_>>())
}

/// `waiter plan --json --out FILE` with each case's extra arguments must
/// exit with its status, name its text in the error, and leave no file.
pub fn assert_plans_refused(cases: &[(&[&str], i32, &str)], file: &str) {
    let never = temp(file);
    let never_s = never.to_str().expect("a UTF-8 temporary path");
    for &(extra, code, text) in cases {
        let mut args = vec!["plan", "--json", "--out", never_s];
        args.extend_from_slice(extra);
        let out = waiter(&args);
        assert_eq!(out.status.code(), Some(code), "{extra:?}");
        let v = json(&out);
        assert!(
            v["error"].as_str().unwrap_or_default().contains(text),
            "{extra:?}: {v}"
        );
        assert!(!never.exists(), "{extra:?} left a file");
    }
}

/// `waiter track` fed `input`: its answers (one JSON value a line) and exit status.
pub fn track(input: &str) -> (Vec<Value>, i32) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_waiter"))
        .arg("track")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // written from another thread: the answers fill the pipe meanwhile
    let mut stdin = child.stdin.take().unwrap();
    let input = input.to_owned();
    let writer = std::thread::spawn(move || stdin.write_all(input.as_bytes()).unwrap());
    let out = child.wait_with_output().unwrap();
    writer.join().unwrap();
    let lines = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    (lines, out.status.code().unwrap())
}

/// Run with a deadline: `None` if it had to be killed.
pub fn run_with_deadline(args: &[String], deadline: Duration) -> Option<Output> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_waiter"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return Some(child.wait_with_output().unwrap());
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}
