//! Human phrases for grammar rules, used in syntax errors instead of pest rule identifiers.

use super::parse::Rule;

/// The phrase naming what `rule` matches, as in "a unit such as `N/m`". `None` for rules that
/// never appear alone in an error (whole-file wrappers).
pub fn rule_phrase(rule: Rule) -> Option<&'static str> {
    Some(match rule {
        Rule::EOI => "the end of the input",
        Rule::WHITESPACE | Rule::COMMENT => return None,
        Rule::file | Rule::single_item | Rule::item => {
            "an item such as `let`, `robot`, `scene`, `element`, `probe` or `task`"
        }
        Rule::single_phase | Rule::phase => "a phase such as `phase grab for 3 s { ... }`",
        Rule::single_stmt | Rule::stmt => "a statement such as `add`, `move`, `retune` or `grip`",
        Rule::keyword => "a keyword",
        Rule::ident_char => "a letter, digit or `_`",
        Rule::ident => "a name",
        Rule::word => "a word",
        Rule::string | Rule::string_inner => "a quoted string",
        Rule::name_list => "a list of names such as `hold_l, hold_r`",
        Rule::let_item => "`let NAME = VALUE`",
        Rule::param_item => "`param NAME = VALUE`",
        Rule::param_bounds => "`in [LOW, HIGH]`",
        Rule::param_kw => "`param`",
        Rule::single_expr => "a value such as `12 cm` or `[0.46, 0.0] m`",
        Rule::robot_item => "`robot NAME = urdf(\"...\") { ... }`",
        Rule::urdf_source => "`urdf(\"package://...\")`",
        Rule::robot_entry => "`arm NAME = chain(BASE -> TIP)` or `rate 1 kHz`",
        Rule::arm_decl => "`arm NAME = chain(BASE -> TIP)`",
        Rule::frame_alts => "a frame name such as `left_gripper`",
        Rule::joint_list => "`joints(\"NAME\", ...)`",
        Rule::rate_decl => "`rate 1 kHz`",
        Rule::start_decl => "`start ARM = [..] rad`",
        Rule::armature_decl => "`armature ARM = [..] kg*m^2`",
        Rule::gravity_decl => "`compensate gravity`",
        Rule::self_collision_decl => "`self_collision on`",
        Rule::xacro_decl => "`xacro_args \"name:=value\"`",
        Rule::bridge_decl => "`bridge ros2 { SETTING VALUE ... }`",
        Rule::bridge_setting => "a bridge setting such as `state_topic \"/joint_states\"`",
        Rule::bridge_arm => "`ARM =`",
        Rule::bridge_kw => "`bridge`",
        Rule::start_kw => "`start`",
        Rule::armature_kw => "`armature`",
        Rule::compensate_kw => "`compensate`",
        Rule::self_collision_kw => "`self_collision`",
        Rule::xacro_args_kw => "`xacro_args`",
        Rule::scene_item => "`scene { ... }`",
        Rule::scene_object => "a scene object such as `table top { ... }`",
        Rule::element_item => "`element NAME = KIND(ARM) { ... }`",
        Rule::body => "a `{ PROPERTY VALUE ... }` block",
        Rule::property => "a property such as `stiffness 500 N/m`",
        Rule::probe_item => "`probe NAME = SIGNAL`",
        Rule::task_item => "`task NAME { ... }`",
        Rule::task_entry => "`phase`, `repeat`, `run`, `parallel`, `when` or `limit`",
        Rule::phase_end => "`for`, `until` or `timeout`",
        Rule::phase_for => "`for DURATION`",
        Rule::phase_until => "`until CONDITION`",
        Rule::phase_timeout => "`timeout DURATION`",
        Rule::condition | Rule::cond_atom | Rule::cond_and | Rule::cond_not => {
            "a condition such as `shoe_force > 2 N`"
        }
        Rule::single_then | Rule::then_clause => {
            "`then goto PHASE`, `then succeed` or `then fail \"MESSAGE\"`"
        }
        Rule::outcome => "`goto PHASE`, `succeed` or `fail \"MESSAGE\"`",
        Rule::goto_outcome => "`goto PHASE`",
        Rule::fail_outcome => "`fail \"MESSAGE\"`",
        Rule::then_kw => "`then`",
        Rule::goto_kw => "`goto`",
        Rule::succeed_kw => "`succeed`",
        Rule::fail_kw => "`fail`",
        Rule::when_kw => "`when`",
        Rule::on_kw => "`on`",
        Rule::on_event => "`timeout` or `done`",
        Rule::when_stmt => "`when CONDITION goto PHASE`",
        Rule::on_stmt => "`on timeout|done OUTCOME`",
        Rule::repeat_block => "`repeat N { phase ... }`",
        Rule::repeat_kw => "`repeat`",
        Rule::repeat_until => "`until CONDITION max N`",
        Rule::max_kw => "`max`",
        Rule::parallel_block => "`parallel { branch NAME { phase ... } ... }`",
        Rule::branch_block => "`branch NAME { phase ... }`",
        Rule::parallel_kw => "`parallel`",
        Rule::race_kw => "`race`",
        Rule::branch_kw => "`branch`",
        Rule::move_frame => "`in tool`",
        Rule::spiral_stmt => "`spiral REFS radius R turns N over T in plane PLANE`",
        Rule::lissajous_stmt => "`lissajous REFS amplitude [A, B] at [F1, F2] in plane PLANE`",
        Rule::in_plane => "`in plane xy`",
        Rule::spiral_kw => "`spiral`",
        Rule::lissajous_kw => "`lissajous`",
        Rule::radius_kw => "`radius`",
        Rule::turns_kw => "`turns`",
        Rule::tool_kw => "`tool`",
        Rule::sequence_item => "`sequence NAME(PARAM: UNIT, ...) { phase ... }`",
        Rule::seq_param => "a parameter such as `dy: cm`",
        Rule::run_stmt => "`run SEQUENCE(ARGS)`",
        Rule::include_item => "`include \"FILE\"`",
        Rule::sequence_kw => "`sequence`",
        Rule::run_kw => "`run`",
        Rule::include_kw => "`include`",
        Rule::or_kw => "`or`",
        Rule::and_kw => "`and`",
        Rule::not_kw => "`not`",
        Rule::comparison => "a comparison such as `shoe_force > 2 N`",
        Rule::cmp_op => "a comparison operator (`>`, `<`, `>=` or `<=`)",
        Rule::add_stmt => "`add ELEMENTS`",
        Rule::capture_stmt => "`capture NAME = MEASUREMENT`",
        Rule::capture_kw => "`capture`",
        Rule::capture_when => "`at start` or `at end`",
        Rule::remove_stmt => "`remove ELEMENTS`",
        Rule::retune_stmt => "`retune ELEMENTS { ... }`",
        Rule::over_clause => "`over DURATION`",
        Rule::move_stmt => "`move REFERENCE to|by|through TARGET`",
        Rule::target_list => "a reference such as `hold_l.reference`",
        Rule::move_kind => "`to`, `by` or `through`",
        Rule::move_timing => "`over DURATION` or `at SPEED`",
        Rule::at_clause => "`at VALUE`",
        Rule::profile => "`linear` or `min_jerk`",
        Rule::oscillate_stmt => "`oscillate REFERENCE amplitude A at F along DIRECTION`",
        Rule::osc_direction => "`along DIRECTION` or `angle A from AXIS in plane PLANE`",
        Rule::osc_along => "`along DIRECTION`",
        Rule::osc_angle => "`angle A from AXIS in plane PLANE`",
        Rule::osc_option => "`phase_offset ANGLE` or `ramp DURATION`",
        Rule::osc_phase => "`phase_offset ANGLE`",
        Rule::osc_ramp => "`ramp DURATION`",
        Rule::grip_stmt => "`grip ARM open|close` or `grip ARM width W`",
        Rule::grip_width => "`width 4 cm [speed 5 cm/s] [force 20 N]`",
        Rule::grip_speed => "`speed 5 cm/s`",
        Rule::grip_force => "`force 20 N`",
        Rule::width_kw => "`width`",
        Rule::speed_kw => "`speed`",
        Rule::force_kw => "`force`",
        Rule::input_item => "`input NAME = ros2 bool|float|pose \"TOPIC\"`",
        Rule::input_max_age => "`max_age 0.5 s`",
        Rule::input_kw => "`input`",
        Rule::max_age_kw => "`max_age`",
        Rule::grip_action => "`open` or `close`",
        Rule::after_clause => "`after DURATION`",
        Rule::push_stmt => "`push ARM with FORCE for DURATION`",
        Rule::release_stmt => "`release OBJECT from ARM`",
        Rule::remove_object_stmt => "`remove object NAME`",
        Rule::object_kw => "`object`",
        Rule::limit_stmt => "`limit KIND VALUE on TARGET`",
        Rule::expr | Rule::postfix_expr | Rule::primary => "a value",
        Rule::infix | Rule::add | Rule::sub | Rule::mul | Rule::div => "an operator",
        Rule::prefix | Rule::neg => "a value",
        Rule::member => "`.NAME`",
        Rule::call_args => "`(ARGUMENTS)`",
        Rule::args => "a list of values",
        Rule::call => "a call such as `diag(...)`",
        Rule::quantity => "a number with a unit such as `500 N/m`",
        Rule::number => "a number",
        Rule::vector => "a vector such as `[0.8, 0.1, 0.2] m`",
        Rule::inner_ws => "whitespace",
        Rule::vector_items => "the entries of a vector",
        Rule::unit => "a unit such as `N/m`",
        Rule::unit_op => "`*` or `/` in a unit",
        Rule::unit_factor | Rule::unit_symbol => "a unit such as `N/m`, `Nm/rad`, `cm` or `deg`",
    })
}

/// How to show the text at byte `at` in an error ("`foo`" or "the end of the file"), and its length in bytes.
pub fn describe_found(src: &str, at: usize) -> (String, usize) {
    let rest = src.get(at..).unwrap_or("");
    let Some(c) = rest.chars().next() else {
        return ("the end of the file".to_string(), 0);
    };
    if c.is_ascii_alphanumeric() || c == '_' {
        let len = rest
            .find(|ch: char| !(ch.is_ascii_alphanumeric() || ch == '_' || ch == '.'))
            .unwrap_or(rest.len());
        return (format!("`{}`", &rest[..len]), len);
    }
    match c {
        '\n' | '\r' => ("the end of the line".to_string(), 0),
        ' ' | '\t' => ("a space".to_string(), 1),
        _ => (format!("`{}`", c.escape_default()), c.len_utf8()),
    }
}

/// The candidate closest to `name` by edit distance, if it is close enough to be a typo.
pub fn closest<'c>(name: &str, candidates: impl Iterator<Item = &'c str>) -> Option<&'c str> {
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let d = edit_distance(name, c);
        if d <= (name.len().max(3) / 3).max(1)
            && best.is_none_or(|(bd, bc)| d < bd || d == bd && c < bc)
        {
            best = Some((d, c));
        }
    }
    best.map(|b| b.1)
}

/// Edit distance counting insertions, deletions, substitutions and swaps of neighbours.
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[i - 2][j - 2] + 1);
            }
            d[i][j] = v;
        }
    }
    d[n][m]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_close_names_only() {
        let words = ["move", "remove", "retune"];
        assert_eq!(closest("mvoe", words.iter().copied()), Some("move"));
        assert_eq!(closest("retun", words.iter().copied()), Some("retune"));
        assert_eq!(closest("banana", words.iter().copied()), None);
    }
}
