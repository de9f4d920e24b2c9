//! SROS2 (DDS Security) as rcl configures it, for every participant the suite
//! makes: the nodes, gp_node's farm and `telecube --evaluators`.
//!
//! - `ROS_SECURITY_ENABLE=true` (exactly, as rcl) turns it on.
//! - `ROS_SECURITY_KEYSTORE` is the keystore (sros2's layout; `nodes/keystore.sh` makes one).
//! - The enclave is `ROS_SECURITY_ENCLAVE_OVERRIDE`, else `--ros-args --enclave`,
//!   else `/`; its files are in `<keystore>/enclaves/<enclave>/` ([`ENCLAVE_FILES`]).
//! - `ROS_SECURITY_STRATEGY=Enforce` refuses to start without them;
//!   anything else (`Permissive`, as rcl's default) starts unsecured and says so.
//!
//! The participant then authenticates with the enclave's certificate, is
//! allowed what its signed permissions allow, and talks to secured
//! participants only (governance: no unauthenticated participants): rustdds'
//! builtin plugins, through ros2-client's `security` feature.

use anyhow::{bail, Result};
use std::path::{Path, PathBuf};

/// The files of an enclave, as `with_ros_default_names` reads them.
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

/// How a participant joins the domain.
#[derive(Clone, Debug, PartialEq)]
pub enum Security {
    /// Unsecured: security is off, or permissive and without its files (`warning` says why).
    Off { warning: Option<String> },
    /// Secured by `enclave`, whose files are in `dir`; `warning` says what
    /// is amiss but does not stop it (a key others may read).
    Enclave { enclave: String, dir: PathBuf, enforce: bool, warning: Option<String> },
}

impl Security {
    /// From the process's environment and `--enclave` (if given).
    pub fn from_env(enclave_arg: Option<&str>) -> Result<Security> {
        Security::from(|name| std::env::var(name).ok(), enclave_arg)
    }

    /// From `env` (a variable's value, if set) and `--enclave`.
    pub fn from(env: impl Fn(&str) -> Option<String>, enclave_arg: Option<&str>) -> Result<Security> {
        match env("ROS_SECURITY_ENABLE") {
            Some(v) if v == "true" => {}
            // rcl reads only the exact "true": say so to whoever meant it.
            Some(v) if ["true", "1", "yes", "on"].contains(&v.trim().to_ascii_lowercase().as_str()) => {
                return Ok(Security::Off {
                    warning: Some(format!(
                        "ROS_SECURITY_ENABLE is {v:?}, not \"true\": security is off (ROS 2 turns it on for the exact \"true\" only)"
                    )),
                })
            }
            _ => return Ok(Security::Off { warning: None }),
        }
        let enforce = env("ROS_SECURITY_STRATEGY").as_deref() == Some("Enforce");
        let enclave = (env("ROS_SECURITY_ENCLAVE_OVERRIDE").filter(|e| !e.is_empty()))
            .or_else(|| enclave_arg.map(str::to_string))
            .unwrap_or_else(|| "/".to_string());
        let problem = |text: String| -> Result<Security> {
            if enforce {
                bail!("SECURITY ERROR: {text} (ROS_SECURITY_STRATEGY=Enforce)")
            }
            Ok(Security::Off {
                warning: Some(format!("{text}: running unsecured (ROS_SECURITY_STRATEGY is not Enforce)")),
            })
        };
        if !enclave.starts_with('/') || enclave.split('/').any(|part| part == ".." || part == ".") {
            bail!("SECURITY ERROR: the enclave {enclave:?} is not an absolute name (like /telecube/lattice_world)");
        }
        let Some(keystore) = env("ROS_SECURITY_KEYSTORE").filter(|k| !k.is_empty()) else {
            return problem("ROS_SECURITY_ENABLE is true but ROS_SECURITY_KEYSTORE is not set".into());
        };
        let dir = Path::new(&keystore).join("enclaves").join(enclave.trim_start_matches('/'));
        if !dir.is_dir() {
            return problem(format!(
                "unable to find a folder matching the name '{enclave}' in '{keystore}/enclaves'"
            ));
        }
        let missing: Vec<&str> = ENCLAVE_FILES.iter().copied().filter(|f| !dir.join(f).is_file()).collect();
        if !missing.is_empty() {
            return problem(format!("the enclave {} lacks {}", dir.display(), missing.join(", ")));
        }
        Ok(Security::Enclave { warning: key_warning(&dir.join("key.pem")), enclave, dir, enforce })
    }

    /// The context options for a participant so secured.
    pub fn options(&self, options: ros2_client::ContextOptions) -> Result<ros2_client::ContextOptions> {
        match self {
            Security::Off { .. } => Ok(options),
            #[cfg(feature = "security")]
            // sros2's keys are not encrypted (and rustdds reads no password yet).
            Security::Enclave { dir, .. } => Ok(options.enable_security(dir, String::new())),
            #[cfg(not(feature = "security"))]
            Security::Enclave { enclave, .. } => bail!(
                "ROS_SECURITY_ENABLE is true (enclave {enclave}) but this build has no DDS Security: \
                 build it with `--features security` (needs libssl-dev and pkg-config)"
            ),
        }
    }

    /// One line for the log: how the participant joins.
    pub fn describe(&self) -> Option<String> {
        match self {
            Security::Off { warning } => warning.clone(),
            Security::Enclave { enclave, enforce, warning, .. } => Some(format!(
                "secured by enclave {enclave} ({}){}",
                if *enforce { "Enforce" } else { "Permissive" },
                warning.as_ref().map_or(String::new(), |w| format!("; WARNING: {w}"))
            )),
        }
    }

    /// What is amiss with how it joins, if anything (the log says it as a warning).
    pub fn warning(&self) -> Option<&str> {
        match self {
            Security::Off { warning } | Security::Enclave { warning, .. } => warning.as_deref(),
        }
    }
}

/// A warning if the private key at `key` may be read by others than its owner.
fn key_warning(key: &Path) -> Option<String> {
    use std::os::unix::fs::PermissionsExt as _;
    let mode = std::fs::metadata(key).ok()?.permissions().mode();
    (mode & 0o077 != 0).then(|| {
        format!(
            "the private key {} may be read by others (mode {:o}): `chmod 600` it",
            key.display(),
            mode & 0o777
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn keystore_with(enclave: &str, files: &[&str]) -> PathBuf {
        let ks = std::env::temp_dir().join(format!("telecube-ks-{}-{}", std::process::id(), files.len()));
        let dir = ks.join("enclaves").join(enclave.trim_start_matches('/'));
        std::fs::create_dir_all(&dir).unwrap();
        for f in files {
            std::fs::write(dir.join(f), "x").unwrap();
        }
        ks
    }

    fn with(vars: &[(&str, &str)], arg: Option<&str>) -> Result<Security> {
        let env: HashMap<String, String> = vars.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Security::from(|k| env.get(k).cloned(), arg)
    }

    #[test]
    fn security_is_on_only_for_true_and_the_enclave_comes_from_the_override_then_the_argument() {
        assert_eq!(with(&[], Some("/a")).unwrap(), Security::Off { warning: None });
        assert_eq!(with(&[("ROS_SECURITY_ENABLE", "0")], None).unwrap(), Security::Off { warning: None });
        let ks = keystore_with("/telecube/w", &ENCLAVE_FILES);
        let ks = ks.to_str().unwrap();
        let on = [("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", ks)];
        match with(&on, Some("/telecube/w")).unwrap() {
            Security::Enclave { enclave, dir, enforce: false, .. } => {
                assert_eq!(enclave, "/telecube/w");
                assert!(dir.ends_with("enclaves/telecube/w"));
            }
            other => panic!("{other:?}"),
        }
        let over = [on[0], on[1], ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/telecube/w")];
        assert!(
            matches!(with(&over, Some("/elsewhere")).unwrap(), Security::Enclave { enclave, .. } if enclave == "/telecube/w")
        );
        // The default enclave "/" has no certificate: permissive runs unsecured, enforce refuses.
        let permissive = with(&on, None).unwrap();
        let lacks =
            |w: &str| w.contains("lacks") && w.contains(", cert.pem,") && w.contains("running unsecured");
        assert!(matches!(&permissive, Security::Off { warning: Some(w) } if lacks(w)), "{permissive:?}");
        let enforce = [on[0], on[1], ("ROS_SECURITY_STRATEGY", "Enforce")];
        let e = with(&enforce, Some("/nowhere")).unwrap_err().to_string();
        assert!(e.contains("unable to find a folder matching the name '/nowhere'"), "{e}");
        assert!(with(&on, Some("/../etc")).is_err());
        assert!(with(&on, Some("relative")).is_err());
    }

    #[test]
    fn a_true_that_is_not_the_exact_true_and_a_key_others_may_read_are_warned_of() {
        use std::os::unix::fs::PermissionsExt as _;
        for v in ["True", "TRUE", "1", "yes"] {
            let off = with(&[("ROS_SECURITY_ENABLE", v)], None).unwrap();
            let w = off.warning().unwrap_or_default().to_string();
            assert!(
                matches!(off, Security::Off { .. }) && w.contains("not \"true\": security is off"),
                "{v}: {w}"
            );
        }
        assert_eq!(with(&[("ROS_SECURITY_ENABLE", "false")], None).unwrap().warning(), None);
        let ks = keystore_with("/telecube/k", &ENCLAVE_FILES);
        let key = ks.join("enclaves/telecube/k/key.pem");
        let on = [("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_KEYSTORE", ks.to_str().unwrap())];
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o644)).unwrap();
        let s = with(&on, Some("/telecube/k")).unwrap();
        assert!(s.describe().unwrap().contains("may be read by others (mode 644)"), "{s:?}");
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        assert_eq!(with(&on, Some("/telecube/k")).unwrap().warning(), None);
    }

    #[test]
    fn enforce_without_a_keystore_refuses_to_start() {
        let e = with(&[("ROS_SECURITY_ENABLE", "true"), ("ROS_SECURITY_STRATEGY", "Enforce")], None)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ROS_SECURITY_KEYSTORE is not set"), "{e}");
    }
}
