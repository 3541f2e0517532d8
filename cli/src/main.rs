//! `activeinf`: inspect the exact matrices of Active Inference in
//! generalised coordinates and the code the `activeinf!` macro generates,
//! and run the thesis's experiments.
//!
//! Exit status: 0 on success, 1 when a command ran but failed (e.g. an
//! expansion error), 2 for unusable input (bad options, numbers, matrices,
//! unreadable or unparsable files), 3 when `simulate`'s run diverged. Every
//! error is one line on stderr.
#![warn(missing_docs)]

mod derive;
mod estimate_noise;
mod expand;
mod finite_differences;
mod format;
mod inspect;
mod observe;
mod parse;
mod progress;
mod simulate;
mod stability;
mod stability_map;
#[cfg(test)]
mod test_support;

use activeinf_config::{config, data, error, table};
use activeinf_plot as plot;
use std::io::{self, Write};
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

use crate::error::Failure;

/// Exact finite differences, precisions and forward models of Active
/// Inference in generalised coordinates, and the code `activeinf!` generates.
#[derive(Debug, Parser)]
#[command(name = "activeinf", version)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The subcommands, one module per group.
#[derive(Debug, Subcommand)]
enum Command {
    /// Finite-difference weights of h^d·y^(d) for d = 0..=p (thesis eq. 4.9–4.11).
    Coefficients(inspect::CoefficientsArgs),
    /// Temporal covariance S, its inverse and the generalised precision S⁻¹ ⊗ diag(σ²)⁻¹ (eq. 3.12–3.14).
    Precision(inspect::PrecisionArgs),
    /// The generalised forward model G̃ with ỹ = G̃ũ (eq. 5.6–5.7).
    ForwardModel(inspect::ForwardModelArgs),
    /// Print the code every activeinf! invocation in a Rust file expands to.
    Expand(expand::ExpandArgs),
    /// Every exact matrix of a configuration's agent, named as activeinf! emits it (with --json, every entry as an
    /// exact string); without CONFIG.toml, table 5.1.
    Derive(derive::DeriveArgs),
    /// Thesis §4.2: MSE of finite-difference derivative estimates (tables 4.2–4.4), figures 4.1–4.5 with --out.
    FiniteDifferences(finite_differences::FiniteDifferencesArgs),
    /// Run a closed-loop simulation of thesis §5.4–5.5 (listing B.8/B.9); without CONFIG.toml, table 5.1.
    /// Exit status 3 when the run diverges.
    Simulate(simulate::SimulateArgs),
    /// Closed-loop stability of the on-line loop (scenario 0) once the window has filled: spectral radius of the
    /// exact transition matrix and its unstable modes; without CONFIG.toml, table 5.1.
    Stability(stability::StabilityArgs),
    /// The spectral radius of the on-line loop over a grid of two parameters: CSV and heat map with --out.
    StabilityMap(stability_map::StabilityMapArgs),
    /// σ and smoothness s of coloured noise from a recording (or from a model's residuals), with 95 % intervals,
    /// as TOML to paste into a configuration.
    EstimateNoise(estimate_noise::EstimateNoiseArgs),
    /// Run a generalised-filtering state observer (role = "observer") on recorded data, against Kalman filters:
    /// estimates.csv and summary.json with --out.
    Observe(observe::ObserveArgs),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return clap_exit(&e),
    };
    let stdout = io::stdout();
    let mut out = stdout.lock();
    let result = match &cli.command {
        Command::Coefficients(args) => inspect::coefficients(args, &mut out),
        Command::Precision(args) => inspect::precision(args, &mut out),
        Command::ForwardModel(args) => inspect::forward(args, &mut out),
        Command::Expand(args) => expand::run(args, &mut out, &mut io::stderr()),
        Command::Derive(args) => derive::run(args, &mut out),
        Command::FiniteDifferences(args) => finite_differences::run(args, &mut out, &mut io::stderr()),
        Command::Simulate(args) => return simulate::command(args, &mut out, &mut io::stderr()),
        Command::Stability(args) => stability::run(args, &mut out),
        Command::StabilityMap(args) => stability_map::run(args, &mut out, &mut io::stderr()),
        Command::EstimateNoise(args) => estimate_noise::run(args, &mut out, &mut io::stderr()),
        Command::Observe(args) => observe::run(args, &mut out),
    };
    let result = result.and_then(|()| out.flush().map_err(Failure::from));
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(failure) => {
            if let Some(message) = failure.message() {
                // Nothing more can be done if stderr itself is closed.
                let _ = writeln!(io::stderr(), "{message}");
            }
            failure.exit_code()
        }
    }
}

/// Help and version go out as clap writes them (status 0); usage errors
/// become one line on stderr with clap's status (2).
fn clap_exit(e: &clap::Error) -> ExitCode {
    let code = u8::try_from(e.exit_code()).unwrap_or(2);
    if !e.use_stderr() {
        let _ = e.print();
        return ExitCode::from(code);
    }
    let line = if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        // clap would print the whole help here; the one-line form names
        // the choices instead.
        let names: Vec<String> = Cli::command().get_subcommands().map(|c| c.get_name().to_string()).collect();
        format!("error: a subcommand is required: {} (see --help)", names.join(", "))
    } else {
        one_line(&e.render().to_string())
    };
    let _ = writeln!(io::stderr(), "{line}");
    ExitCode::from(code)
}

/// Folds clap's multi-line error into one line: the message, the indented
/// lines under it (missing arguments, possible values) as a list, tips in
/// parentheses, and no usage block.
fn one_line(rendered: &str) -> String {
    let mut message = String::new();
    let mut items = Vec::new();
    let mut tips = Vec::new();
    for line in rendered.lines() {
        let trimmed = line.trim();
        if trimmed.starts_with("Usage:") || trimmed.starts_with("For more information") {
            break;
        }
        if trimmed.is_empty() {
            continue;
        }
        if let Some(tip) = trimmed.strip_prefix("tip:") {
            tips.push(tip.trim().to_string());
        } else if message.is_empty() {
            message.push_str(trimmed);
        } else {
            items.push(trimmed.to_string());
        }
    }
    if !items.is_empty() {
        message.push(' ');
        message.push_str(&items.join(", "));
    }
    if !tips.is_empty() {
        message.push_str(" (tip: ");
        message.push_str(&tips.join("; "));
        message.push(')');
    }
    message.push_str(" (see --help)");
    message
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cli_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn clap_errors_fold_into_one_line() {
        let rendered = "error: unexpected argument '--stencl' found\n\n  tip: a similar argument exists: \
                        '--stencil'\n\nUsage: activeinf coefficients --stencil <STENCIL>\n\nFor more information, \
                        try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "error: unexpected argument '--stencl' found (tip: a similar argument exists: '--stencil') (see --help)"
        );
    }

    #[test]
    fn listed_values_are_joined() {
        let rendered = "error: the following required arguments were not provided:\n  --stencil <STENCIL>\n  \
                        --accuracy <O>\n\nUsage: activeinf coefficients\n";
        assert_eq!(
            one_line(rendered),
            "error: the following required arguments were not provided: --stencil <STENCIL>, --accuracy <O> \
             (see --help)"
        );
    }
}
