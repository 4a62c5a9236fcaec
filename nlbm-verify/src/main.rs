//! `nlbm`: the command-line front end of the NLBM harness.
//!
//! - `nlbm verify [--fidelity quick|standard|paper] [--case NAME]... [--out DIR]`
//!   runs the paper's cases, compares with the references, writes
//!   `results.json`, the CSV tables, VTK files and `report.md`; exits 0 when
//!   every gate passes or fails as a declared known gap, 1 when a gate fails
//!   or a known gap passes (with `--strict` also when a known gap fails), 2
//!   on bad usage.
//! - `nlbm render DIR` re-renders `report.md` from a finished run.
//! - `nlbm run SCENE.toml --out DIR [--threads N] [--quiet]` runs one scene
//!   file (`nlbm_cases::scene`, run by `nlbm_cases::runner`),
//!   `nlbm case NAME --fidelity F --out DIR` a built-in case as a scene:
//!   exit 0 done, 1 solver failure, 2 bad input
//!   (nothing written), 130 interrupted.
//! - `nlbm stability --dim 2|3 [--plane stress|strain] --nu V [--form F]...`
//!   Bloch-wave analysis of the infinite lattice: the minimum of
//!   `lambda_min(K(q)) / (E |q a|^2)`, where it occurs and STABLE/UNSTABLE;
//!   exits 0 stable, 1 unstable, 2 bad usage. With `--sweep FROM:TO:STEP
//!   --out DIR` it writes a CSV table and a PNG plot per form instead
//!   (exit 0 when written).
//! - `nlbm cut-energy --dim 2|3 [--gc VALUE] [--step DEG]` the energy to
//!   cut a straight crack through the lattice over its normal, with its
//!   minimum, maximum and max/min; exit 0, 2 on bad usage.

use clap::{Parser, Subcommand};
use nlbm_cases::Fidelity;
use nlbm_core::material::Section;
use nlbm_core::stability::{BlochParams, TangentialForm, Verdict};
use nlbm_verify::error::Error;
use nlbm_verify::meter::Meter;
use nlbm_verify::report::render;
use nlbm_verify::run::{verify, Progress, VerifyOptions};
use nlbm_verify::stability::{self as stab, LatticeChoice, UsageError};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "nlbm",
    version,
    about = "Non-local lattice bond model: verification harness"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the paper's benchmarks, compare with references, write the report.
    Verify {
        /// quick (minutes), standard (the committed report) or paper (the paper's sizes).
        #[arg(long, default_value = "quick", value_parser = Fidelity::parse)]
        fidelity: Fidelity,
        /// Run only this case (repeatable): poisson-block, block-hole, sen-plate,
        /// jenq-shah-beam, aa-plate, lattice-orientation, stability.
        #[arg(long = "case")]
        cases: Vec<String>,
        /// Output folder [default: reports/<fidelity>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
        /// Keep the other cases of DIR/results.json (same fidelity) and
        /// replace only those run now.
        #[arg(long)]
        update: bool,
        /// Exit 1 also when a known gap fails as expected.
        #[arg(long)]
        strict: bool,
    },
    /// Bloch-wave stability of the infinite lattice at one Poisson's ratio,
    /// or a sweep over Poisson's ratio written as CSV and PNG.
    Stability {
        /// Dimension: 2 or 3.
        #[arg(long)]
        dim: usize,
        /// 2D plane mode: stress or strain.
        #[arg(long)]
        plane: Option<String>,
        /// Poisson's ratio (3D: -0.5 < nu < 0.5; 2D: -1 < nu < 0.5).
        #[arg(long, allow_negative_numbers = true)]
        nu: Option<f64>,
        /// Tangential form: paper, variational or pairwise (repeatable)
        /// [default: paper; for --sweep all three].
        #[arg(long = "form")]
        forms: Vec<String>,
        /// Bonds, as a scene's `[lattice] bonds`: nlbm, classical or
        /// nlbm-dilatation [default: nlbm].
        #[arg(long)]
        bonds: Option<String>,
        /// Free-surface correction, as a scene's `[lattice] surface`: none
        /// or line-end [default: none]; changes the finite-lattice warnings.
        #[arg(long)]
        surface: Option<String>,
        /// FROM:TO:STEP of Poisson's ratio: write a table and a plot per form.
        #[arg(long, allow_hyphen_values = true)]
        sweep: Option<String>,
        /// Output folder of --sweep.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The lattice's cut energy Gamma(m), the energy to cut a straight
    /// crack of normal m per unit area: a table over the normal, the
    /// cheapest and the dearest planes and max/min.
    CutEnergy {
        /// Dimension: 2 or 3.
        #[arg(long)]
        dim: usize,
        /// Fracture energy Gc [J/m^2] the lattice is calibrated to: adds a
        /// column of Gamma [J/m^2] (Gamma = Gc along a lattice axis).
        #[arg(long, allow_negative_numbers = true)]
        gc: Option<f64>,
        /// 2D: step of the normal's angle [deg] over 0..90 [default: 7.5].
        #[arg(long, allow_negative_numbers = true)]
        step: Option<f64>,
    },
    /// Run one scene file; write summary.json, particles.csv, history.csv,
    /// particles.vtu (and crack_paths.csv when the paths are tracked) to
    /// DIR. Exit 0 done, 1 solver failure, 2 bad input (nothing written),
    /// 130 interrupted.
    Run {
        /// The scene (TOML).
        #[arg(required_unless_present = "resume")]
        scene: Option<PathBuf>,
        /// Output folder (created).
        #[arg(long, required_unless_present = "resume")]
        out: Option<PathBuf>,
        /// Continue the loading run in DIR from its checkpoint.bin (with the
        /// scene.toml kept there); the result is bit-identical to an
        /// uninterrupted run.
        #[arg(long, value_name = "DIR", conflicts_with_all = ["scene", "out"])]
        resume: Option<PathBuf>,
        /// Worker threads [default: all cores]; results do not depend on it.
        #[arg(long)]
        threads: Option<usize>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Run a built-in case (poisson-block, block-hole, sen-plate,
    /// jenq-shah-beam, aa-plate-beta-{0,15,30,45,62.5}) as a scene, like
    /// `nlbm run`.
    Case {
        /// poisson-block, block-hole, sen-plate, jenq-shah-beam or
        /// aa-plate-beta-BETA (BETA = 0, 15, 30, 45, 62.5 deg).
        name: String,
        /// quick, standard or paper.
        #[arg(long, default_value = "quick", value_parser = Fidelity::parse)]
        fidelity: Fidelity,
        /// Output folder (created).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads [default: all cores].
        #[arg(long)]
        threads: Option<usize>,
        /// No progress output.
        #[arg(long)]
        quiet: bool,
    },
    /// Re-render report.md and its figures from DIR/results.json.
    Render {
        /// A folder written by `nlbm verify`.
        dir: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Verify {
            fidelity,
            cases,
            out,
            quiet,
            update,
            strict,
        } => {
            let out = out.unwrap_or_else(|| PathBuf::from("reports").join(fidelity.name()));
            let progress = if quiet {
                Progress::Quiet
            } else {
                Progress::auto()
            };
            let opts = VerifyOptions {
                fidelity,
                cases,
                out: out.clone(),
                update,
            };
            let results = match verify(&opts, &progress) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("nlbm verify: {e}");
                    return ExitCode::from(2);
                }
            };
            if let Err(e) = render(&out) {
                eprintln!("nlbm verify: rendering the report failed: {e}");
                return ExitCode::from(1);
            }
            println!("wrote {}", out.join("report.md").display());
            let failures = results.failures();
            if !failures.is_empty() {
                println!("failing: {}", failures.join("; "));
            }
            let gaps = results.known_gaps();
            if !gaps.is_empty() {
                let names: Vec<String> = gaps
                    .iter()
                    .map(|(c, k)| format!("{c}: {}", k.quantity))
                    .collect();
                println!(
                    "known gaps (expected to fail{}): {}",
                    if strict {
                        "; --strict: they fail the run"
                    } else {
                        ""
                    },
                    names.join("; ")
                );
            }
            println!("{}", results.verdict_line());
            ExitCode::from(results.exit_code(strict))
        }
        Command::Stability {
            dim,
            plane,
            nu,
            forms,
            bonds,
            surface,
            sweep,
            out,
        } => match stability_command(
            dim,
            plane.as_deref(),
            nu,
            &forms,
            (bonds.as_deref(), surface.as_deref()),
            sweep.as_deref(),
            out,
        ) {
            Ok(code) => code,
            Err(e) => {
                eprintln!("nlbm stability: {e}");
                ExitCode::from(2)
            }
        },
        Command::CutEnergy { dim, gc, step } => {
            match nlbm_verify::cut_energy::report(dim, gc, step) {
                Ok(text) => {
                    print!("{text}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("nlbm cut-energy: {e}");
                    ExitCode::from(2)
                }
            }
        }
        Command::Run {
            scene,
            out,
            resume,
            threads,
            quiet,
        } => match (scene, out, resume) {
            (_, _, Some(dir)) => {
                scene_command("run", Input::Resume(dir.clone()), &dir, threads, quiet)
            }
            (Some(scene), Some(out), None) => {
                scene_command("run", Input::File(scene), &out, threads, quiet)
            }
            _ => {
                eprintln!("nlbm run: give SCENE.toml --out DIR, or --resume DIR");
                ExitCode::from(2)
            }
        },
        Command::Case {
            name,
            fidelity,
            out,
            threads,
            quiet,
        } => scene_command("case", Input::Case(name, fidelity), &out, threads, quiet),
        Command::Render { dir } => match render(&dir) {
            Ok(()) => {
                println!("wrote {}", dir.join("report.md").display());
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("nlbm render: {e}");
                ExitCode::from(2)
            }
        },
    }
}

enum Input {
    File(PathBuf),
    Resume(PathBuf),
    Case(String, Fidelity),
}

/// `nlbm run` and `nlbm case`: read and build (exit 2 on bad input, before
/// anything is written), then run and write ([`nlbm_cases::runner`]) with
/// progress on stderr ([`Meter`]).
fn scene_command(
    cmd: &str,
    input: Input,
    out: &std::path::Path,
    threads: Option<usize>,
    quiet: bool,
) -> ExitCode {
    use nlbm_cases::runner::{self, Outcome, RunOptions};
    use nlbm_cases::scene::{builtin, Scene};
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;
    let fail = |e: &dyn std::fmt::Display| {
        eprintln!("nlbm {cmd}: {e}");
        ExitCode::from(2)
    };
    if threads == Some(0) {
        return fail(&"--threads 0: give at least 1 thread");
    }
    let limit = runner::memory_limit();
    let scene = match &input {
        Input::File(p) => Scene::read(p),
        Input::Resume(dir) => Scene::read(&dir.join("scene.toml")),
        Input::Case(name, f) => match builtin::scene_text(name, *f) {
            Ok(text) => Scene::parse(&format!("<case {name} ({})>", f.name()), &text),
            Err(e) => return fail(&e),
        },
    };
    let scene = match scene {
        Ok(s) => s,
        Err(e) => return fail(&e),
    };
    let built = match scene.build(limit) {
        Ok(b) => b,
        Err(e) => return fail(&e),
    };
    // first SIGINT/SIGTERM: stop at the next ADR step and write;
    // a second one while that is pending ends the process at once (exit 130)
    let interrupt = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let ok = signal_hook::flag::register_conditional_shutdown(sig, 130, interrupt.clone())
            .and_then(|_| signal_hook::flag::register(sig, interrupt.clone()));
        if let Err(e) = ok {
            eprintln!("nlbm {cmd}: warning: cannot handle signal {sig}: {e}");
        }
    }
    let mut opts = RunOptions {
        threads,
        memory_limit: Some(limit),
        ..RunOptions::new(out)
    };
    if let Input::Resume(_) = input {
        opts = opts.resuming();
    }
    let outcome = runner::run(&scene, built, &opts, &mut Meter::new(quiet, interrupt));
    match outcome.map(|f| f.outcome) {
        Ok(Outcome::Done) => {
            if !quiet {
                println!("wrote {}", out.display());
            }
            ExitCode::SUCCESS
        }
        Ok(Outcome::Failed(e)) => {
            eprintln!(
                "nlbm {cmd}: {e} (results of the last finite state in {})",
                out.display()
            );
            ExitCode::from(1)
        }
        Ok(Outcome::Interrupted) => {
            eprintln!(
                "nlbm {cmd}: interrupted; results so far in {}",
                out.display()
            );
            ExitCode::from(130)
        }
        Err(e) if e.is_usage() => fail(&e),
        Err(e) => {
            eprintln!("nlbm {cmd}: {e}");
            ExitCode::from(1)
        }
    }
}

/// `nlbm stability`: `Err` is a usage error (exit 2).
fn stability_command(
    dim: usize,
    plane: Option<&str>,
    nu: Option<f64>,
    forms: &[String],
    (bonds, surface): (Option<&str>, Option<&str>),
    sweep: Option<&str>,
    out: Option<PathBuf>,
) -> Result<ExitCode, Error> {
    let section = stab::section(dim, plane)?;
    let lattice = LatticeChoice::parse(bonds, surface)?;
    let mut fs = forms
        .iter()
        .map(|f| stab::form(f))
        .collect::<Result<Vec<_>, _>>()?;
    let params = BlochParams::default();
    match (nu, sweep) {
        (Some(_), Some(_)) => {
            Err(UsageError::Options("give either --nu V or --sweep FROM:TO:STEP, not both").into())
        }
        (None, None) => Err(UsageError::Options(
            "give --nu V (one point) or --sweep FROM:TO:STEP --out DIR",
        )
        .into()),
        (None, Some(spec)) => {
            let nus = stab::sweep_values(spec)?;
            let out = out.ok_or(UsageError::Options(
                "--sweep needs --out DIR for the table and the plot",
            ))?;
            if fs.is_empty() {
                fs = TangentialForm::ALL.to_vec();
            }
            sweep_command(section, &lattice, &fs, &nus, &out, &params)
        }
        (Some(v), None) => {
            if out.is_some() {
                return Err(UsageError::Options("--out goes with --sweep only").into());
            }
            if fs.is_empty() {
                fs = vec![TangentialForm::Paper];
            }
            point_command(dim, section, &lattice, &fs, v, &params)
        }
    }
}

/// `nlbm stability --sweep`: every value checked before any is analysed,
/// then the table and the plot per form.
fn sweep_command(
    section: Section,
    lattice: &LatticeChoice,
    fs: &[TangentialForm],
    nus: &[f64],
    out: &std::path::Path,
    params: &BlochParams,
) -> Result<ExitCode, Error> {
    for &f in fs {
        for &v in nus {
            check(section, lattice, f, v)?;
        }
    }
    let (files, points) = stab::write_sweep(section, lattice, fs, nus, out, params)?;
    for p in &points {
        println!(
            "{:<12} nu = {:>8.4}  min ratio = {:>11.4e}  {}",
            p.form.name(),
            p.nu,
            p.min_ratio,
            p.verdict.to_string().to_uppercase()
        );
    }
    for f in files {
        println!("wrote {}", out.join(f).display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `nlbm stability --nu V`: one point per form; exit 1 when one is
/// unstable.
fn point_command(
    dim: usize,
    section: Section,
    lattice: &LatticeChoice,
    fs: &[TangentialForm],
    v: f64,
    params: &BlochParams,
) -> Result<ExitCode, Error> {
    for &f in fs {
        check(section, lattice, f, v)?;
    }
    let mut stable = true;
    for &f in fs {
        let p = stab::analyse(section, lattice, f, v, params)?;
        let q: Vec<String> = p.q_over_pi.iter().map(|x| format!("{x:.3}")).collect();
        println!(
            "{}D {}, {} form{}, nu = {v}: min lambda_min(K(q)) / (E |q a|^2) = {:.6e} at \
             q a = ({}) pi: {}",
            dim,
            section.name(),
            f.name(),
            lattice.describe(),
            p.min_ratio,
            q.join(", "),
            match p.verdict {
                Verdict::Stable => "STABLE",
                Verdict::Marginal => "UNSTABLE (marginal: a zero-energy mechanism)",
                Verdict::Unstable => "UNSTABLE",
            }
        );
        for w in &p.assessment.warnings {
            println!("  warning: {w}");
        }
        stable &= p.verdict == Verdict::Stable;
    }
    Ok(if stable {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// The calibration's range, as a usage error naming `--nu`.
fn check(
    section: Section,
    lattice: &LatticeChoice,
    f: TangentialForm,
    v: f64,
) -> Result<(), UsageError> {
    lattice
        .check(section, f, v)
        .map(|_| ())
        .map_err(|source| UsageError::Nu { nu: v, source })
}
