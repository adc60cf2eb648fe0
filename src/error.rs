//! The one distinction `main` needs: was it the user's input (exit 2) or
//! the system (exit 1)?

/// A mistake in what the user asked for: a flag, a path, a size.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

/// Shorthand for returning a `BadInput` through `anyhow`.
pub fn bad_input(message: impl Into<String>) -> anyhow::Error {
    BadInput(message.into()).into()
}

/// Whether an error chain was caused by the user's input.
pub fn is_bad_input(error: &anyhow::Error) -> bool {
    error.chain().any(|e| {
        e.is::<BadInput>()
            || matches!(
                e.downcast_ref::<crate::vulkan::VkError>(),
                Some(crate::vulkan::VkError::NoSuchDevice(_))
            )
    })
}
