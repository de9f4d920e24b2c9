//! `telecube eval`: run a program on a lone module (no neighbours, nothing sensed)
//! and print, per tick, the root value and the registers.

use super::ProgramOptions;
use crate::input;
use anyhow::{bail, Context, Result};
use std::process::ExitCode;
use telecube_program::{Interpreter, LoneModule, DEFAULT_BUDGET};

#[derive(clap::Args)]
pub struct Args {
    /// Program file (`-` reads standard input).
    #[arg(value_name = "FILE")]
    file: String,
    /// Initial register values, comma-separated; their count is the register count.
    #[arg(long, default_value = "0,0,0,0", value_name = "V,V,...")]
    regs: String,
    /// The module's cell.
    #[arg(long, default_value = "0,0,0", value_name = "X,Y,Z")]
    pos: String,
    /// Seed of the module's random stream (RandDir).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Number of ticks to run.
    #[arg(long, default_value_t = 1)]
    ticks: u32,
    /// Node evaluations allowed per tick.
    #[arg(long, default_value_t = DEFAULT_BUDGET)]
    budget: u32,
    /// One JSON object per tick instead of a table.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    opts: ProgramOptions,
}

fn numbers<T: std::str::FromStr>(text: &str, what: &str) -> Result<Vec<T>>
where
    T::Err: std::error::Error + Send + Sync + 'static,
{
    text.split(',')
        .map(|s| s.trim().parse::<T>().with_context(|| format!("{what}: \"{s}\" is not a number")))
        .collect()
}

pub fn run(a: Args) -> Result<ExitCode> {
    let set = input::primitive_set(a.opts.primitives.as_deref())?;
    let p = input::program(&a.file, &set, a.opts.limits())?;
    let regs: Vec<f64> = numbers(&a.regs, "--regs")?;
    if regs.is_empty() || regs.iter().any(|r| !r.is_finite()) {
        bail!("--regs needs at least one finite value");
    }
    let pos: Vec<i32> = numbers(&a.pos, "--pos")?;
    let [x, y, z] = pos[..] else { bail!("--pos needs three integers X,Y,Z") };
    let mut module = LoneModule::new(regs, [x, y, z], a.seed);
    let mut interp = Interpreter::new(a.budget);
    for tick in 0..a.ticks {
        let out = interp.run(&p, &mut module);
        if a.json {
            let line = serde_json::json!({
                "tick": tick,
                "value": out.value,
                "registers": module.registers,
                "evaluated": out.evaluated,
                "exhausted": out.exhausted,
            });
            println!("{line}");
        } else {
            let regs: Vec<String> = module.registers.iter().map(|r| format!("{r}")).collect();
            let note = if out.exhausted { "  (budget exhausted)" } else { "" };
            println!("tick {tick:4}  value {:<10}  registers [{}]{note}", out.value, regs.join(", "));
        }
    }
    Ok(ExitCode::SUCCESS)
}
