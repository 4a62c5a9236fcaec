//! Stamps the binary with the commit it is built from, so that a report
//! names the code that produced it (not the checkout it happens to run in).

use std::process::Command;

/// What `git args` prints, trimmed (`None` when git fails or is absent).
fn git(args: &[&str]) -> Option<String> {
    Command::new("git")
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

fn main() {
    // `git describe --dirty` would refresh and rewrite the index that this
    // script watches, so every later cargo command (maturin's after
    // `cargo test`) would run it again and rebuild the crate; a status
    // without optional locks reads the same changes and writes nothing
    let describe = match git(&["describe", "--always", "--abbrev=10"]) {
        Some(commit) => {
            let status = [
                "--no-optional-locks",
                "status",
                "--porcelain",
                "--untracked-files=no",
            ];
            match git(&status) {
                Some(changes) if !changes.is_empty() => format!("{commit}-dirty"),
                _ => commit,
            }
        }
        None => "unknown".into(),
    };
    println!("cargo:rustc-env=NLBM_COMMIT={describe}");
    // rebuild the stamp when HEAD or the index moves, or a source changes;
    // in a git worktree `.git` is a file, so ask git where HEAD lives
    let git_path = |name: &str| git(&["rev-parse", "--git-path", name]);
    let branch = git(&["symbolic-ref", "-q", "HEAD"]).and_then(|r| git_path(&r));
    for p in [
        git_path("HEAD"),
        git_path("index"),
        branch,
        Some("src".into()),
    ]
    .into_iter()
    .flatten()
    {
        println!("cargo:rerun-if-changed={p}");
    }
}
