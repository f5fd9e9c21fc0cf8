//! The run configs shipped with iil: every `data/experiments/*.toml`, compiled in under its
//! file's stem, so that the command and the Python package know them outside the repository
//! (`iil-teach run --config cartpole_dcoach`, `iil.teach.run("cartpole_dcoach")`). A test
//! checks that [`SHIPPED`] is exactly that directory.

/// `(name, TOML text)` of each shipped config, `data/experiments/<name>.toml`, by name.
macro_rules! shipped {
    ($($name:literal),* $(,)?) => {
        &[$(($name, include_str!(concat!("../../../data/experiments/", $name, ".toml")))),*]
    };
}

/// Every shipped config: its name and its TOML text, sorted by name.
pub const SHIPPED: &[(&str, &str)] = shipped![
    "cartpole_dcoach",
    "cartpole_direct",
    "cartpole_hgdagger",
    "cartpole_tips",
    "kuka_dcoach",
    "kuka_dcoach_overhead",
    "kuka_hgdagger",
    "kuka_hgdagger_overhead",
    "lander_cont_dcoach",
    "lander_cont_dcoach_gaussian",
    "lander_cont_direct",
    "lander_cont_hgdagger",
    "lander_cont_tips",
    "lander_cont_tips_gaussian",
    "lander_cont_tips_heavy",
    "lander_cont_tips_qp",
    "lander_dcoach",
    "lander_hgdagger",
    "lander_tips",
    "late_cartpole_dcoach",
    "late_cartpole_tips",
    "late_lander_dcoach",
    "reacher_dcoach_naive",
    "reacher_hgdagger",
    "reacher_tips",
    "reacher_tips_qp",
    "reacher_tips_two_level",
];

/// The TOML text of the shipped config `name`.
pub fn get(name: &str) -> Option<&'static str> {
    SHIPPED
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, text)| *text)
}

/// The shipped configs' names, sorted.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|(name, _)| *name).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_the_experiments_directory() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/experiments");
        let mut files: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|entry| entry.unwrap().path())
            .filter(|path| path.extension().is_some_and(|e| e == "toml"))
            .map(|path| path.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(
            names(),
            files,
            "SHIPPED (crates/iil-teach/src/configs.rs) lists every data/experiments/*.toml, sorted"
        );
    }

    #[test]
    fn a_name_gives_its_text() {
        assert!(
            get("cartpole_dcoach")
                .unwrap()
                .contains("env = \"CartPole-v0\"")
        );
        assert_eq!(get("cartpole_dcoach.toml"), None);
    }
}
