//! A program on the arm itself: the draft as the firmware stores it, and what to tell the person
//! about the arm's stored program and each request's outcome. Plain, tested on the host; the
//! Programs panel's "On the arm" part (`ui::programs::device`) wires it to the link.

use ik_core::program::stored::{PROGRAM_CAPACITY, ProgramInfo, StoredProgram};

use super::Draft;
use crate::i18n::{t, t_with};
use crate::link::ProgramEvent;

/// Which request an outcome answers: the words differ.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Asked {
    /// Store the draft.
    Upload,
    /// Run what is stored.
    Run,
    /// Say what is stored.
    Query,
}

/// The draft in the firmware's compact form ([`StoredProgram`]).
///
/// # Errors
/// Why it cannot be stored: the draft does not read, or it does not fit (more than
/// [`PROGRAM_CAPACITY`] waypoints, a name of more than 24 ASCII characters, a dwell too long).
pub fn stored_program(draft: &Draft) -> Result<StoredProgram, String> {
    let program = draft
        .program()
        .map_err(|why| t_with("programs.nothing_to_store", &[("why", &why)]))?;
    StoredProgram::from_waypoints(&program.name, &program.limits, &program.waypoints).map_err(
        |why| {
            t_with(
                "programs.arm_cannot_store",
                &[("why", &why), ("max", &PROGRAM_CAPACITY)],
            )
        },
    )
}

/// What the arm stores, in a line.
#[must_use]
pub fn stored_text(info: Option<ProgramInfo>) -> String {
    match info {
        None => t("programs.stored_not_asked"),
        Some(i) if i.waypoints == 0 => t("programs.stored_none"),
        Some(i) => {
            let running = if i.running {
                t_with(
                    "programs.stored_running",
                    &[("n", &(u16::from(i.waypoint) + 1))],
                )
            } else {
                String::new()
            };
            let crc = format!("{:08X}", i.crc);
            let args: [(&str, &dyn std::fmt::Display); 4] = [
                ("name", &i.name.as_str()),
                ("n", &i.waypoints),
                ("crc", &crc),
                ("running", &running),
            ];
            if i.waypoints == 1 {
                t_with("programs.stored_one", &args)
            } else {
                t_with("programs.stored_many", &args)
            }
        }
    }
}

/// A request's outcome, for the person: whether it is a fault, and its words.
#[must_use]
pub fn outcome_text(asked: Asked, event: ProgramEvent) -> (bool, String) {
    match (asked, event) {
        (_, ProgramEvent::Stored(i)) => (
            false,
            t_with(
                "programs.outcome_stored",
                &[("name", &i.name.as_str()), ("n", &i.waypoints)],
            ),
        ),
        (_, ProgramEvent::Reported(i)) => (false, stored_text(Some(i))),
        (_, ProgramEvent::Started) => (false, t("programs.outcome_started")),
        (Asked::Upload, ProgramEvent::Refused { reason, waypoint }) => (
            true,
            match waypoint {
                Some(w) => t_with(
                    "programs.outcome_refused_waypoint",
                    &[("n", &(u16::from(w) + 1)), ("reason", &reason)],
                ),
                None => t_with("programs.outcome_refused_program", &[("reason", &reason)]),
            },
        ),
        (_, ProgramEvent::Refused { reason, .. }) => (
            true,
            t_with("programs.outcome_refused", &[("reason", &reason)]),
        ),
        (Asked::Query, ProgramEvent::Unanswered) => (true, t("programs.outcome_query_unanswered")),
        (Asked::Upload, ProgramEvent::Unanswered) => {
            (true, t("programs.outcome_upload_unanswered"))
        }
        (Asked::Run, ProgramEvent::Unanswered) => (true, t("programs.outcome_run_unanswered")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ik_core::program::stored::ProgramName;
    use ik_core::proto::Reason;

    fn info(waypoints: u8, running: bool) -> ProgramInfo {
        ProgramInfo {
            name: ProgramName::new("pick").unwrap(),
            waypoints,
            crc: 0x0012_abcd,
            running,
            waypoint: 2,
        }
    }

    #[test]
    fn the_shipped_template_fits_the_arm_and_round_trips() {
        let text = include_str!("../../../assets/programs/pick-and-place.json");
        let draft = Draft::read(text).unwrap();
        let stored = stored_program(&draft).unwrap();
        assert_eq!(stored.len(), draft.waypoints().len());
        let mut record = [0u8; ik_core::program::stored::MAX_PROGRAM_RECORD];
        let n = stored.encode_record(&mut record).unwrap();
        assert_eq!(StoredProgram::decode_record(&record[..n]).unwrap(), stored);
    }

    #[test]
    fn a_program_the_arm_cannot_hold_says_why() {
        let mut draft = Draft::default();
        assert!(
            stored_program(&draft)
                .unwrap_err()
                .starts_with("Nothing to store")
        );
        let w = super::super::at_pose(&ik_core::Arm::paper().home);
        for _ in 0..PROGRAM_CAPACITY + 1 {
            draft.record(w.clone()).unwrap();
        }
        let why = stored_program(&draft).unwrap_err();
        assert!(why.contains("up to 64 waypoints"), "{why}");
    }

    #[test]
    fn every_outcome_has_its_words() {
        assert_eq!(stored_text(None), "Not asked yet.");
        assert_eq!(
            stored_text(Some(info(0, false))),
            "The arm stores no program."
        );
        assert_eq!(
            stored_text(Some(info(5, true))),
            "The arm stores “pick”: 5 waypoints, CRC 0012ABCD, running (waypoint 3)."
        );
        let refused = ProgramEvent::Refused {
            reason: Reason::ProgramCrc,
            waypoint: Some(3),
        };
        let (fault, text) = outcome_text(Asked::Upload, refused);
        assert!(
            fault && text.starts_with("The arm refused waypoint 4 ("),
            "{text}"
        );
        assert!(
            outcome_text(Asked::Query, ProgramEvent::Unanswered)
                .1
                .contains("older")
        );
        assert!(!outcome_text(Asked::Upload, ProgramEvent::Stored(info(5, false))).0);
    }
}
