//! The Vulkan instance, the validation layer and the debug messenger that
//! routes its messages to `log` and counts them.

use std::ffi::{c_void, CStr};
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Arc;

use ash::{ext::debug_utils, vk};

use super::{Check, VkError, VkResult};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to make the instance.
#[derive(Clone, Debug)]
pub struct InstanceDesc {
    /// Ask for the Khronos validation layer (used only where installed).
    pub validation: bool,
    /// Instance extensions beyond debug utils (a window's surface ones).
    pub extensions: Vec<&'static CStr>,
}

impl Default for InstanceDesc {
    /// Validation is on in debug builds (and so in tests) and off in release
    /// builds; `MARCHER_VALIDATION=1` or `=0` overrides either.
    fn default() -> Self {
        // `app::run` has refused a value that is neither.
        let validation = super::env_switch("MARCHER_VALIDATION")
            .ok()
            .flatten()
            .unwrap_or(cfg!(debug_assertions));
        Self {
            validation,
            extensions: Vec::new(),
        }
    }
}

/// Counts of validation messages, shared with the messenger callback.
#[derive(Default)]
struct Counters {
    errors: AtomicU32,
    warnings: AtomicU32,
}

/// A handle on an instance's validation counts that outlives the instance,
/// so that messages sent while the device and instance are destroyed (leaked
/// objects are reported then) can still be read.
#[derive(Clone)]
pub struct ValidationCounts(Arc<Counters>);

impl ValidationCounts {
    pub fn errors(&self) -> u32 {
        self.0.errors.load(Ordering::Relaxed)
    }

    pub fn warnings(&self) -> u32 {
        self.0.warnings.load(Ordering::Relaxed)
    }
}

pub struct Instance {
    pub entry: ash::Entry,
    pub raw: ash::Instance,
    messenger: Option<(debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    /// Shared so the callback's user-data pointer stays valid when `Instance`
    /// moves, and readable after it is gone.
    counters: Arc<Counters>,
    validation: bool,
}

impl Instance {
    pub fn new(desc: &InstanceDesc) -> VkResult<Self> {
        // SAFETY: loading the system loader runs its initialisers; that is
        // what any Vulkan program does. `MARCHER_VULKAN_LOADER` names another
        // library file (used by tests to check the missing-loader message).
        let entry = unsafe {
            match std::env::var_os("MARCHER_VULKAN_LOADER") {
                Some(path) => ash::Entry::load_from(path),
                None => ash::Entry::load(),
            }
        }
        .map_err(|e| VkError::Loader(e.to_string()))?;

        // SAFETY: plain queries on a loaded entry.
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .check("listing instance layers")?;
        let has_validation = layers
            .iter()
            .any(|l| l.layer_name_as_c_str() == Ok(VALIDATION_LAYER));
        // SAFETY: a plain query on the loaded entry.
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .check("listing instance extensions")?;
        let has_debug_utils = extensions
            .iter()
            .any(|e| e.extension_name_as_c_str() == Ok(debug_utils::NAME));

        let validation = desc.validation && has_validation;
        if desc.validation && !has_validation {
            log::warn!(
                "validation requested but VK_LAYER_KHRONOS_validation is not installed \
                 (Debian package vulkan-validationlayers)"
            );
        }
        let layer_names: Vec<*const i8> = if validation {
            vec![VALIDATION_LAYER.as_ptr()]
        } else {
            vec![]
        };
        let mut extension_names: Vec<*const i8> = if has_debug_utils {
            vec![debug_utils::NAME.as_ptr()]
        } else {
            vec![]
        };
        for e in &desc.extensions {
            if !extensions
                .iter()
                .any(|x| x.extension_name_as_c_str() == Ok(*e))
            {
                return Err(VkError::MissingExtension(e.to_string_lossy().into_owned()));
            }
            extension_names.push(e.as_ptr());
        }

        let counters = Arc::<Counters>::default();
        let mut messenger_info = vk::DebugUtilsMessengerCreateInfoEXT::default()
            .message_severity(
                vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
                    | vk::DebugUtilsMessageSeverityFlagsEXT::WARNING,
            )
            .message_type(
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            )
            .pfn_user_callback(Some(on_message))
            .user_data(Arc::as_ptr(&counters) as *mut c_void);

        let app_info = vk::ApplicationInfo::default()
            .application_name(c"marcher")
            .application_version(vk::make_api_version(0, 0, 1, 0))
            .engine_name(c"marcher")
            .api_version(vk::API_VERSION_1_2);
        // With validation, synchronization validation too: a missing or
        // wrong barrier is an error like any other. The layer provides the
        // extension that asks for it.
        // SAFETY: a plain query.
        let sync_validation = validation
            && unsafe { entry.enumerate_instance_extension_properties(Some(VALIDATION_LAYER)) }
                .unwrap_or_default()
                .iter()
                .any(|e| e.extension_name_as_c_str() == Ok(ash::ext::validation_features::NAME));
        if sync_validation {
            extension_names.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layer_names)
            .enabled_extension_names(&extension_names);
        if has_debug_utils {
            // Chained so that messages from instance creation itself are seen.
            create_info = create_info.push_next(&mut messenger_info);
        }
        if sync_validation {
            // Pushed after the messenger's info, so that it goes in front of
            // it and that info's own chain stays empty (it is used again to
            // make the messenger).
            create_info = create_info.push_next(&mut features);
        }

        // SAFETY: every pointer in create_info outlives the call.
        let raw = unsafe { entry.create_instance(&create_info, None) }.map_err(|r| match r {
            vk::Result::ERROR_INCOMPATIBLE_DRIVER => VkError::NoDevice,
            r => VkError::Call {
                what: "creating the Vulkan instance".into(),
                result: r,
            },
        })?;

        let messenger = if has_debug_utils {
            let loader = debug_utils::Instance::new(&entry, &raw);
            // SAFETY: the instance is alive; the messenger is destroyed before it.
            match unsafe { loader.create_debug_utils_messenger(&messenger_info, None) } {
                Ok(m) => Some((loader, m)),
                Err(e) => {
                    // SAFETY: the instance was just made here and nothing else holds it.
                    unsafe { raw.destroy_instance(None) };
                    return Err(e).check("creating the debug messenger");
                }
            }
        } else {
            None
        };

        Ok(Self {
            entry,
            raw,
            messenger,
            counters,
            validation,
        })
    }

    /// Whether the validation layer is active.
    pub fn validation(&self) -> bool {
        self.validation
    }

    /// Whether VK_EXT_debug_utils is enabled (object names, labels).
    pub fn debug_utils(&self) -> bool {
        self.messenger.is_some()
    }

    /// Validation errors reported so far.
    pub fn validation_errors(&self) -> u32 {
        self.counters.errors.load(Ordering::Relaxed)
    }

    /// The counts, readable after the instance is dropped.
    pub fn validation_counts(&self) -> ValidationCounts {
        ValidationCounts(self.counters.clone())
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the device made from this instance is gone (Device owns the
        // Instance and destroys its device first).
        unsafe {
            if let Some((loader, messenger)) = self.messenger.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
        let errors = self.validation_errors();
        if errors > 0 {
            log::error!("{errors} Vulkan validation error(s) were reported during this run");
        }
    }
}

unsafe extern "system" fn on_message(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    kind: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: the layer passes valid data for the duration of the call, and
    // user_data points into the Arc'd Counters, alive until the messenger is destroyed.
    let message = unsafe {
        data.as_ref()
            .and_then(|d| d.message_as_c_str())
            .map(|m| m.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    // SAFETY: user_data is the Counters the instance registered with the
    // messenger, kept alive (an Arc) until the messenger is destroyed.
    let counters = unsafe { (user_data as *const Counters).as_ref() };
    if !kind.intersects(
        vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
            | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
    ) {
        // The loader's own chatter (a driver manifest it could not read,
        // say); what matters of it reaches the user as an error result.
        log::info!("vulkan loader: {message}");
        return vk::FALSE;
    }
    if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
        if let Some(c) = counters {
            c.errors.fetch_add(1, Ordering::Relaxed);
        }
        log::error!("vulkan validation: {message}");
    } else {
        if let Some(c) = counters {
            c.warnings.fetch_add(1, Ordering::Relaxed);
        }
        log::warn!("vulkan validation: {message}");
    }
    vk::FALSE
}
