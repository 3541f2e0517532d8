//! The key table's configuration defaults are what a configuration file
//! gets without the key: for every key of a controller's configuration
//! whose default the table gives as a literal TOML value, a file that sets
//! the key to it simulates, derives and analyses exactly as an empty file.

mod common;

use activeinf_exact::spec::keys::{FrontEnd, Roles, ValueKind, KEYS};
use common::{activeinf, stderr, stdout, Scratch};

/// `` `[2]` `` as `[2]`: a TOML number, string or array. Prose defaults
/// ("table 5.1's", "zeros", `` `smoothness` ``, the noise's own) are not.
fn literal(default: &str) -> Option<&str> {
    let value = default.strip_prefix('`')?.strip_suffix('`')?;
    let toml = value.starts_with(|c: char| c.is_ascii_digit() || "-\"[".contains(c));
    (toml && !value.contains('`')).then_some(value)
}

/// Every output of the commands that read a controller's configuration.
fn outputs(config: &str) -> Vec<String> {
    [&["simulate", config, "--json"][..], &["derive", config, "--json"], &["stability", config, "--json"]]
        .iter()
        .map(|args| {
            let output = activeinf(args);
            format!("{} exits {:?}: {}{}", args[0], output.status.code(), stdout(&output), stderr(&output))
        })
        .collect()
}

#[test]
fn every_literal_config_default_is_what_a_file_without_the_key_gets() {
    let scratch = Scratch::new("config-defaults");
    let config = scratch.write("config.toml", "");
    let empty = outputs(&config);
    assert!(empty[0].starts_with("simulate exits Some(0): {"), "table 5.1 simulates: {}", empty[0]);
    let mut checked = Vec::new();
    for key in KEYS.iter().filter(|k| k.read_by(FrontEnd::Config) && !matches!(k.roles, Roles::Observer)) {
        let Some(value) = key.config_default.and_then(literal) else { continue };
        if matches!(key.value, ValueKind::Table | ValueKind::Tables) {
            continue;
        }
        let text = match key.split() {
            ("", name) => format!("{name} = {value}\n"),
            (table, name) => format!("[{table}]\n{name} = {value}\n"),
        };
        scratch.write("config.toml", &text);
        let keyed = outputs(&config);
        if let Some((with, without)) = keyed.iter().zip(&empty).find(|(with, without)| with != without) {
            panic!("the table's default `{}` changes what the file gives:\n{with}\ninstead of\n{without}", text.trim());
        }
        checked.push(key.path);
    }
    for path in ["embedding_order", "sample_time", "stencil", "plant.A", "process_noise.sigma", "forward_model"] {
        assert!(checked.contains(&path), "the default of `{path}` was not checked: {checked:?}");
    }
}
