//! `iil-teach configs`: the shipped run configs, listed or one printed.

use std::io::Write;

use anyhow::{Context, bail};
use iil_teach::configs;
use iil_teach::run_config::RunConfig;

/// Without `name`, a line per shipped config: its name, env, algorithm, teacher and training
/// episodes; with it, that config's TOML text.
pub fn list_configs(name: Option<&str>, out: &mut dyn Write) -> anyhow::Result<()> {
    if let Some(name) = name {
        let Some(text) = configs::get(name) else {
            bail!(
                "no shipped config {name:?}; one of {}",
                configs::names().join(", ")
            );
        };
        write!(out, "{text}")?;
        return Ok(());
    }
    for (name, text) in configs::SHIPPED {
        let run = RunConfig::from_toml(text)
            .and_then(|c| c.resolve())
            .with_context(|| format!("the shipped config {name}"))?;
        writeln!(
            out,
            "{name:<28} {:<26} {:<10} {:<18} {:>4} episodes",
            run.env,
            run.algorithm.name().name(),
            run.teacher_kind.name(),
            run.episodes
        )?;
    }
    Ok(())
}
