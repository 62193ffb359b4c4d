//! Law specifications in RON: the shipped files load, bad files are refused with a position or a
//! parameter name, and a spec survives a RON round trip unchanged.

use entrain::contact::{ContactLaw, LawSpec, LawVisitor};
use entrain::load::{LoadError, law_from_file, law_from_str};

struct Name;
impl LawVisitor for Name {
    type Output = String;
    fn visit<L: ContactLaw>(self, law: L) -> String {
        law.name()
    }
}

fn scenario(path: &str) -> String {
    format!("{}/scenarios/contacts/{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn shipped_law_files_load_and_name_their_law() {
    let table1 = law_from_file(scenario("table1.ron")).unwrap();
    assert_eq!(table1.build(Name).unwrap(), "linear+linear+none");
    let hm = law_from_file(scenario("hertz_mindlin_glass.ron")).unwrap();
    assert_eq!(hm.build(Name).unwrap(), "hertz+mindlin+epsd");
    assert_eq!(hm.name(), "hertz+mindlin+epsd");
}

#[test]
fn round_trip_through_ron_is_lossless() {
    for file in ["table1.ron", "hertz_mindlin_glass.ron"] {
        let spec = law_from_file(scenario(file)).unwrap();
        let text = ron::ser::to_string_pretty(&spec, ron::ser::PrettyConfig::default()).unwrap();
        let back: LawSpec = ron::from_str(&text).unwrap();
        assert_eq!(spec, back, "{file}:\n{text}");
    }
}

fn syntax_error(text: &str) -> (usize, usize, String) {
    match law_from_str(text, "bad.ron") {
        Err(LoadError::Syntax {
            file,
            line,
            column,
            message,
        }) => {
            assert_eq!(file, "bad.ron");
            (line, column, message)
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn unknown_field_is_refused_with_its_position_and_name() {
    let (line, column, message) = syntax_error(
        "(\n  normal: Linear(stiffness: 1e8, damping: CriticalRatio(0.5)),\n  tangental: None,\n)",
    );
    assert_eq!(line, 3, "{message}");
    assert!(column >= 3, "{column}");
    assert!(message.contains("tangental"), "{message}");
    let (line, _, message) =
        syntax_error("(normal: Linear(stiffness: 1e8, damping: CriticalRatio(0.5), stifness: 2))");
    assert_eq!(line, 1);
    assert!(message.contains("stifness"), "{message}");
}

#[test]
fn missing_field_and_wrong_type_are_refused_with_a_position() {
    let (line, _, message) = syntax_error("(\n  normal: Linear(\n    stiffness: 1e8,\n  ),\n)");
    assert!(message.contains("damping"), "{message}");
    assert_eq!(line, 4, "{message}");
    let (_, _, message) =
        syntax_error("(normal: Linear(stiffness: \"stiff\", damping: CriticalRatio(0.5)))");
    assert!(!message.is_empty());
    let (_, _, message) = syntax_error("(normal: Linear(stiffness: 1e8, damping: Viscous(0.5)))");
    assert!(message.contains("Viscous"), "{message}");
}

#[test]
fn out_of_range_values_name_the_file_and_parameter() {
    let err = law_from_str(
        "(normal: Linear(stiffness: -1e8, damping: CriticalRatio(0.5)))",
        "neg.ron",
    )
    .unwrap_err();
    let text = err.to_string();
    assert!(
        text.starts_with("neg.ron: law: normal stiffness = -100000000"),
        "{text}"
    );
    assert!(text.contains("finite and > 0"), "{text}");
    let err = law_from_str(
        "(normal: Linear(stiffness: 1e8, damping: Restitution(1.2)))",
        "e.ron",
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("restitution = 1.2: must be in (0, 1]"),
        "{err}"
    );
    let err = law_from_file("/nonexistent/law.ron").unwrap_err();
    assert!(
        matches!(err, LoadError::Io { .. }) && err.to_string().starts_with("/nonexistent/law.ron")
    );
}
