//! Any text given to the PDDL front end yields a result or diagnostics, never a panic:
//! the bytes are read as a domain and as a problem, and whatever parses is checked,
//! grounded, explained and validated against an empty plan.
#![no_main]

use libfuzzer_sys::fuzz_target;
use souschef::pddl;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // A domain and a problem may be given in one input, separated by a form feed.
    let (domain_text, problem_text) = text.split_once('\u{c}').unwrap_or((text, text));
    let domain = pddl::parse_domain(domain_text, "fuzz-domain.pddl");
    let problem = pddl::parse_problem(problem_text, "fuzz-problem.pddl");
    if let Err(d) = &domain {
        let _ = d.to_string();
    }
    let _ = pddl::parse_plan(text, "fuzz.plan");
    if let (Ok(d), Ok(p)) = (&domain, &problem) {
        if pddl::check(d, Some(p)).is_ok() {
            if let Ok(g) = pddl::ground(d, p) {
                let _ = g.state_from_atoms(g.reachable_atoms());
            }
            let _ = pddl::explain_unreachable(d, p);
            let _ = pddl::validate(d, p, &[]);
        } else {
            let _ = pddl::check(d, None);
        }
    }
});
