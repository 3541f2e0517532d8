//! The expansion of the thesis model (table 5.1), formatted by prettyplease,
//! checked in so that every change to generated code shows in a diff. Run
//! with `UPDATE_SNAPSHOTS=1` to rewrite the snapshot after an intended change.

use std::path::Path;

/// The macro input of table 5.1: the agent of thesis §5.3.
const TABLE_5_1: &str = "
    /// Table 5.1.
    pub Table51 {
        plant: { A: [[-1]], B: [[1]], C: [[1]] },
        embedding_order: 3,
        accuracy: 1,
        stencil: backward,
        sample_time: 0.001,
        process_noise: { sigma: [0.05], smoothness: 0.1 },
        observation_noise: { sigma: [0.05], smoothness: 0.1 },
        learning_rate: { perception: 0.2, action: 0.1 },
    }
";

const SNAPSHOT: &str = "tests/snapshots/thesis_table_5_1.rs";

#[test]
fn thesis_expansion_matches_its_snapshot() {
    let tokens = TABLE_5_1.parse().expect("the input splits into tokens");
    let expansion = activeinf_codegen::try_expand(tokens).expect("the thesis model expands");
    let file = syn::parse2::<syn::File>(expansion).expect("the expansion is a sequence of items");
    let actual = prettyplease::unparse(&file);
    // The expansion is the agent: a snapshot of anything less would pass for it.
    for item in ["pub struct Table51", "fn update_full(&mut self)", "impl ::activeinf::__private::Agent for Table51"] {
        assert!(actual.contains(item), "the expansion lacks `{item}`:\n{actual}");
    }
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(SNAPSHOT);
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
        std::fs::write(&path, &actual).expect("the snapshot is writable");
        return;
    }
    let expected = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {SNAPSHOT} ({e}); run with UPDATE_SNAPSHOTS=1 to create it"));
    if actual != expected {
        let first = actual.lines().zip(expected.lines()).position(|(a, e)| a != e);
        let line = first.unwrap_or(actual.lines().count().min(expected.lines().count()));
        panic!(
            "the expansion of the thesis model differs from {SNAPSHOT} from line {} on:\n  snapshot:  {}\n  expansion: {}\n\
             If the change is intended, rerun with UPDATE_SNAPSHOTS=1 and review the diff of the snapshot.",
            line + 1,
            expected.lines().nth(line).unwrap_or("(end of file)"),
            actual.lines().nth(line).unwrap_or("(end of file)"),
        );
    }
}
