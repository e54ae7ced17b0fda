//! DDS Security (SROS2) for the bridge and `imp sim-serve`: an enclave of an SROS2 keystore
//! (`KEYSTORE/enclaves/<enclave>/`), found and checked before the participant is created, and
//! handed to RustDDS's built-in authentication, access control and cryptography plugins.

use crate::diagnostics::Diagnostic;
use crate::rules::enclave_problem;
use ros2_client::dds::rustdds::{DomainParticipantBuilder, DomainParticipantSecurityConfigFiles};
use std::path::{Path, PathBuf};

/// Diagnostic code of a keystore, enclave or security file the bridge cannot use.
pub const SECURITY: &str = "imp::ros2-security";
/// The enclave a participant uses when none is given.
pub const DEFAULT_ENCLAVE: &str = "/imp";

/// The files of an SROS2 enclave (the names `rmw_dds_common` looks for), what each one is and
/// the PEM/S-MIME marker its text must hold.
pub const ENCLAVE_FILES: [(&str, &str, &str); 6] = [
    (
        "identity_ca.cert.pem",
        "the identity CA's certificate",
        "-----BEGIN CERTIFICATE-----",
    ),
    (
        "cert.pem",
        "this participant's identity certificate",
        "-----BEGIN CERTIFICATE-----",
    ),
    (
        "key.pem",
        "this participant's private key",
        "PRIVATE KEY-----",
    ),
    (
        "permissions_ca.cert.pem",
        "the permissions CA's certificate",
        "-----BEGIN CERTIFICATE-----",
    ),
    (
        "governance.p7s",
        "the signed domain governance",
        "MIME-Version",
    ),
    (
        "permissions.p7s",
        "this participant's signed permissions",
        "MIME-Version",
    ),
];

/// Security of one participant: the enclave `enclave` (a path such as `/imp`) of the SROS2
/// keystore `keystore`.
#[derive(Clone, Debug, PartialEq)]
pub struct Security {
    pub keystore: PathBuf,
    pub enclave: String,
}

impl Security {
    /// The enclave's folder: `KEYSTORE/enclaves/<enclave without its leading />`.
    pub fn enclave_dir(&self) -> PathBuf {
        let mut dir = self.keystore.join("enclaves");
        for token in self.enclave.trim_start_matches('/').split('/') {
            dir.push(token);
        }
        dir
    }

    /// `enclave /imp of keystore /path`, for messages and the run summary.
    pub fn describe(&self) -> String {
        format!(
            "enclave {} of keystore {}",
            self.enclave,
            self.keystore.display()
        )
    }

    /// Checks the enclave's name, folder and files (present, readable, and of the right kind),
    /// returning the folder.
    pub fn check(&self) -> Result<PathBuf, Diagnostic> {
        let err = |msg: String, help: String| Err(Diagnostic::error(SECURITY, msg).with_help(help));
        if let Some(why) = enclave_problem(&self.enclave) {
            return err(
                format!("`{}` is not an enclave name: {why}", self.enclave),
                "enclaves are paths like `/imp` or `/robots/panda` (`ros2 security create_enclave KEYSTORE /imp`)".into(),
            );
        }
        if !self.keystore.is_dir() {
            return err(
                format!(
                    "the keystore `{}` is not a folder",
                    self.keystore.display()
                ),
                "give --keystore the folder `ros2 security create_keystore` made (it holds `enclaves/`, `public/` and `private/`); docs/robots.md shows how to make one with openssl".into(),
            );
        }
        let dir = self.enclave_dir();
        if !dir.is_dir() {
            let hint = if self.keystore.join("cert.pem").is_file() {
                "; the keystore folder itself holds `cert.pem`: give --keystore the keystore, whose enclaves are in `enclaves/`"
            } else {
                ""
            };
            return err(
                format!(
                    "the keystore `{}` has no enclave `{}` (no folder `{}`){hint}",
                    self.keystore.display(),
                    self.enclave,
                    dir.display()
                ),
                format!(
                    "make it with `ros2 security create_enclave {} {}`, or name an enclave the keystore has (--enclave)",
                    self.keystore.display(),
                    self.enclave
                ),
            );
        }
        for (file, what, marker) in ENCLAVE_FILES {
            check_file(&dir.join(file), what, marker)?;
        }
        Ok(dir)
    }

    /// `builder` with RustDDS's built-in security plugins on this enclave's files (after
    /// [`Security::check`]).
    pub fn apply(
        &self,
        builder: DomainParticipantBuilder,
    ) -> Result<DomainParticipantBuilder, Diagnostic> {
        let dir = self.check()?;
        // SROS2 keys are not encrypted; RustDDS takes no password for identity keys anyway.
        let files =
            DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
        Ok(builder.builtin_security(files))
    }
}

/// One enclave file: readable, and holding `marker` (a PEM or S/MIME header).
fn check_file(path: &Path, what: &str, marker: &str) -> Result<(), Diagnostic> {
    let text = std::fs::read(path).map_err(|e| {
        Diagnostic::error(
            SECURITY,
            format!("cannot read {what} `{}`: {e}", path.display()),
        )
        .with_help("an SROS2 enclave holds cert.pem, key.pem, identity_ca.cert.pem, permissions_ca.cert.pem, governance.p7s and permissions.p7s (`ros2 security create_enclave` makes them; docs/robots.md shows how with openssl)")
    })?;
    let text = String::from_utf8_lossy(&text);
    if !text.contains(marker) {
        let kind = if marker.starts_with("MIME") {
            "an S/MIME signed document (`openssl smime -sign ... -text`)"
        } else if marker.contains("PRIVATE") {
            "a PEM private key"
        } else {
            "a PEM certificate"
        };
        return Err(Diagnostic::error(
            SECURITY,
            format!("{what} `{}` is not {kind}", path.display()),
        )
        .with_help("remake the enclave (`ros2 security create_enclave`, or the openssl recipe in docs/robots.md)"));
    }
    Ok(())
}

/// The security of a participant: `keystore` and `enclave` as given (flags, then the script),
/// else SROS2's environment: `ROS_SECURITY_KEYSTORE` when `ROS_SECURITY_ENABLE` is `true`, and
/// `ROS_SECURITY_ENCLAVE_OVERRIDE`; the enclave defaults to [`DEFAULT_ENCLAVE`]. `None`: no
/// security. `env` reads a variable.
pub fn resolve_security(
    keystore: Option<&Path>,
    enclave: Option<&str>,
    env: &dyn Fn(&str) -> Option<String>,
) -> Result<Option<Security>, Diagnostic> {
    let var = |name: &str| {
        env(name)
            .map(|v| v.trim().to_string())
            .filter(|v| !v.is_empty())
    };
    let enabled_by_env = var("ROS_SECURITY_ENABLE").is_some_and(|v| v == "true");
    let keystore = match keystore {
        Some(k) => Some(k.to_path_buf()),
        None if enabled_by_env => match var("ROS_SECURITY_KEYSTORE") {
            Some(k) => Some(PathBuf::from(k)),
            None => {
                return Err(Diagnostic::error(
                    SECURITY,
                    "ROS_SECURITY_ENABLE is `true` but no keystore is given",
                )
                .with_help("set ROS_SECURITY_KEYSTORE, or give --keystore DIR"));
            }
        },
        None => None,
    };
    let Some(keystore) = keystore else {
        if let Some(e) = enclave {
            return Err(Diagnostic::error(
                SECURITY,
                format!("enclave `{e}` is given without a keystore"),
            )
            .with_help("give --keystore DIR (or `keystore` in the script's bridge block, or ROS_SECURITY_KEYSTORE with ROS_SECURITY_ENABLE=true)"));
        }
        return Ok(None);
    };
    let enclave = enclave
        .map(str::to_string)
        .or_else(|| var("ROS_SECURITY_ENCLAVE_OVERRIDE"))
        .unwrap_or_else(|| DEFAULT_ENCLAVE.to_string());
    Ok(Some(Security { keystore, enclave }))
}

/// [`resolve_security`] on the process environment.
pub fn resolve_security_from_env(
    keystore: Option<&Path>,
    enclave: Option<&str>,
) -> Result<Option<Security>, Diagnostic> {
    resolve_security(keystore, enclave, &|name| std::env::var(name).ok())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env_of(pairs: &[(&str, &str)]) -> impl Fn(&str) -> Option<String> {
        let owned: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        move |name| {
            owned
                .iter()
                .find(|(k, _)| k == name)
                .map(|(_, v)| v.clone())
        }
    }

    #[test]
    fn enclave_dir() {
        let s = Security {
            keystore: "/k".into(),
            enclave: "/robots/panda".into(),
        };
        assert_eq!(s.enclave_dir(), PathBuf::from("/k/enclaves/robots/panda"));
    }

    #[test]
    fn flags_then_sros2_environment() {
        let none = env_of(&[]);
        assert_eq!(resolve_security(None, None, &none).ok(), Some(None));
        let s = resolve_security(Some(Path::new("/k")), None, &none)
            .ok()
            .flatten();
        assert_eq!(s.map(|s| s.enclave), Some("/imp".to_string()));
        let ros = env_of(&[
            ("ROS_SECURITY_ENABLE", "true"),
            ("ROS_SECURITY_KEYSTORE", "/ks"),
            ("ROS_SECURITY_ENCLAVE_OVERRIDE", "/robot"),
        ]);
        let s = resolve_security(None, None, &ros).ok().flatten();
        assert_eq!(
            s,
            Some(Security {
                keystore: "/ks".into(),
                enclave: "/robot".into()
            })
        );
        // Flags win over the environment.
        let s = resolve_security(Some(Path::new("/k")), Some("/imp2"), &ros)
            .ok()
            .flatten();
        assert_eq!(
            s,
            Some(Security {
                keystore: "/k".into(),
                enclave: "/imp2".into()
            })
        );
        // A keystore without ROS_SECURITY_ENABLE=true is not used.
        let off = env_of(&[("ROS_SECURITY_KEYSTORE", "/ks")]);
        assert_eq!(resolve_security(None, None, &off).ok(), Some(None));
        let on_without = env_of(&[("ROS_SECURITY_ENABLE", "true")]);
        let d = resolve_security(None, None, &on_without).expect_err("no keystore");
        assert_eq!(d.code, SECURITY);
        let d = resolve_security(None, Some("/imp"), &none).expect_err("no keystore");
        assert!(d.message.contains("without a keystore"), "{}", d.message);
    }

    #[test]
    fn missing_keystore_enclave_and_files_are_diagnostics() {
        let dir = std::env::temp_dir().join(format!("imp-sec-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let s = |enclave: &str| Security {
            keystore: dir.clone(),
            enclave: enclave.into(),
        };
        let msg = |s: Security| s.check().expect_err("bad").message;
        assert!(msg(s("/imp")).contains("is not a folder"));
        std::fs::create_dir_all(dir.join("enclaves/imp")).expect("dir");
        assert!(msg(s("/other")).contains("has no enclave `/other`"));
        assert!(msg(s("imp")).contains("not an enclave name"));
        assert!(msg(s("/imp")).contains("cannot read the identity CA's certificate"));
        for (file, _, marker) in ENCLAVE_FILES {
            std::fs::write(dir.join("enclaves/imp").join(file), marker).expect("file");
        }
        assert!(s("/imp").check().is_ok());
        std::fs::write(dir.join("enclaves/imp/cert.pem"), "garbage").expect("file");
        let m = msg(s("/imp"));
        assert!(
            m.contains("identity certificate") && m.contains("is not a PEM certificate"),
            "{m}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}
