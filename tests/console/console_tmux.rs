//! The real binary in a real terminal: tmux runs `souschef`, `send-keys` types, and
//! `capture-pane` reads the screen. Skipped with a note when tmux is missing, unless
//! SOUSCHEF_REQUIRE_PEERS=1.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    name: String,
}

impl Tmux {
    fn available() -> bool {
        let found = Command::new("tmux")
            .arg("-V")
            .output()
            .is_ok_and(|o| o.status.success());
        if !found {
            assert!(
                std::env::var("SOUSCHEF_REQUIRE_PEERS").as_deref() != Ok("1"),
                "tmux is required (SOUSCHEF_REQUIRE_PEERS=1) but missing"
            );
            eprintln!("note: tmux is not installed; skipping the terminal test");
        }
        found
    }

    fn start(name: &str, data: &Path, width: u16, height: u16) -> Tmux {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", name])
            .output();
        let binary = env!("CARGO_BIN_EXE_souschef");
        // An empty configuration file: the session's own settings (offline) apply.
        let config = data.join("config").join("souschef.toml");
        std::fs::create_dir_all(data.join("config")).unwrap();
        std::fs::write(&config, "").unwrap();
        let command = format!(
            "env SOUSCHEF_DATA='{}' SOUSCHEF_CONFIG='{}' '{binary}'",
            data.display(),
            config.display()
        );
        let status = Command::new("tmux")
            .args(["new-session", "-d", "-s", name, "-x"])
            .arg(width.to_string())
            .arg("-y")
            .arg(height.to_string())
            .arg(command)
            .status()
            .unwrap();
        assert!(status.success());
        Tmux {
            name: name.to_string(),
        }
    }

    fn screen(&self) -> String {
        let output = Command::new("tmux")
            .args(["capture-pane", "-p", "-t", &self.name])
            .output()
            .unwrap();
        String::from_utf8_lossy(&output.stdout).into_owned()
    }

    fn keys(&self, keys: &[&str]) {
        let status = Command::new("tmux")
            .args(["send-keys", "-t", &self.name])
            .args(keys)
            .status()
            .unwrap();
        assert!(status.success());
    }

    fn wait_for(&self, what: &str, holds: impl Fn(&str) -> bool) -> String {
        let deadline = Instant::now() + Duration::from_secs(20);
        loop {
            let screen = self.screen();
            if holds(&screen) {
                return screen;
            }
            assert!(
                Instant::now() < deadline,
                "timed out waiting for {what}; the screen:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn alive(&self) -> bool {
        Command::new("tmux")
            .args(["has-session", "-t", &self.name])
            .output()
            .is_ok_and(|o| o.status.success())
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", &self.name])
            .output();
    }
}

#[test]
fn the_console_starts_plans_approves_stops_and_quits_in_a_real_terminal() {
    if !Tmux::available() {
        return;
    }
    let data = tempfile::tempdir().unwrap();
    let name = format!("souschef-test-{}", std::process::id());
    let tmux = Tmux::start(&name, data.path(), 100, 30);
    let screen = tmux.wait_for("the main screen", |s| {
        s.contains("Recipe: butter-sunny-side-up")
    });
    assert!(
        screen.contains("Put the butter in the frying pan"),
        "{screen}"
    );
    assert!(screen.contains("space stop"), "{screen}");

    // The very first key press must reach the console: an unanswered terminal query at
    // start-up once swallowed it.
    tmux.keys(&["c"]);
    // The session opens on its functions file already; the conversion's backend shows
    // once the recipe is converted again.
    tmux.wait_for("the converted sequence", |s| {
        s.contains("pour(butter") && s.contains("offline")
    });

    tmux.keys(&["?"]);
    tmux.wait_for("the help overlay", |s| {
        s.contains("Keys on the main screen")
    });
    tmux.keys(&["Escape"]);
    tmux.wait_for("the help to close", |s| {
        !s.contains("Keys on the main screen")
    });

    tmux.keys(&[":", "zoo", "Tab"]);
    tmux.wait_for("the completed command", |s| s.contains(":zoom"));
    tmux.keys(&["Enter"]);
    tmux.wait_for("the zoomed plan", |s| !s.contains("Recipe: butter"));
    tmux.keys(&["Escape"]);
    tmux.wait_for("the panes again", |s| s.contains("Recipe: butter"));

    tmux.keys(&["p"]);
    let screen = tmux.wait_for("the plan", |s| s.contains("filled in"));
    assert!(screen.contains("+(hold "), "{screen}");

    // Approving runs one action at a time in the simulated kitchen, until the robot
    // holds something (the session's scene has it fetch the bowl first).
    let mut approvals = 0;
    while !tmux.screen().contains("✓ +(hold ") {
        assert!(
            approvals < 4,
            "no grasp among the first actions: {}",
            tmux.screen()
        );
        let done_before = tmux.screen().matches('✓').count();
        tmux.keys(&["a"]);
        approvals += 1;
        tmux.wait_for("the action done", |s| s.matches('✓').count() > done_before);
    }

    tmux.keys(&["Space"]);
    tmux.wait_for("the stopped mode and the safe-shutdown offer", |s| {
        s.contains("STOPPED") && s.contains("safe shutdown")
    });
    tmux.keys(&["y"]);
    tmux.wait_for("the safe-shutdown plan", |s| {
        s.contains("safe shutdown: burners off")
    });

    // Quitting with the bowl still held asks first; running the shutdown makes the
    // kitchen safe, and then there is nothing to ask about: the converted sequence is
    // the one the session's functions file holds.
    tmux.keys(&["q"]);
    tmux.wait_for("the unsafe-kitchen question", |s| {
        s.contains("The kitchen is not safe") && s.contains("Quit anyway?")
    });
    tmux.keys(&["n"]);
    tmux.keys(&["A"]);
    tmux.wait_for("the safe shutdown done", |s| {
        s.contains("✓ +(place small-bowl")
    });
    tmux.keys(&["q"]);
    let deadline = Instant::now() + Duration::from_secs(10);
    while tmux.alive() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(!tmux.alive(), "the console did not quit: {}", tmux.screen());
}
