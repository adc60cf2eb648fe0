//! Blocks of memory the host and the shaders share, each defined once, as a
//! Rust struct: `shared_block!` gives the struct its member list (name,
//! byte offset, GLSL declaration, its doc's first line), from which the GLSL
//! declarations are generated (`blocks`) and the offsets test reads what to
//! compare with the compiled SPIR-V. The structs are `#[repr(C)]` and laid
//! out in rows of 16 bytes (a vec3 and a scalar, or four scalars; structs
//! whole rows), so std140 and std430 give the offsets Rust gives.

/// One member of a shared block.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Member {
    pub name: &'static str,
    /// Its byte offset in the Rust struct, which the shaders' must equal.
    pub offset: usize,
    pub size: usize,
    /// Its GLSL declaration without the `;`, e.g. `vec3 eye`,
    /// `LightParams lights[8]`.
    pub declaration: String,
    /// The first line of its doc comment, for the generated GLSL.
    pub doc: &'static str,
}

/// A struct the shaders declare too.
pub trait Block: bytemuck::Pod {
    /// Its GLSL name.
    const NAME: &'static str;
    /// Its members in order.
    fn members() -> Vec<Member>;

    /// Its members as GLSL lines, each with its doc as a comment.
    fn glsl_members() -> String {
        let mut s = String::new();
        for m in Self::members() {
            s.push_str("    ");
            s.push_str(&m.declaration);
            s.push(';');
            if !m.doc.is_empty() {
                s.push_str(" // ");
                s.push_str(m.doc);
            }
            s.push('\n');
        }
        s
    }

    /// `struct NAME { ... };`, for a block nested in another.
    fn glsl_struct() -> String {
        format!("struct {} {{\n{}}};\n", Self::NAME, Self::glsl_members())
    }
}

/// How a member of a Rust type is declared in GLSL.
pub trait GlslType {
    fn declare(name: &str) -> String;
}

macro_rules! glsl_types {
    (single: $($s:ty => $sg:literal),*; arrays_too: $($v:ty => $vg:literal),* $(,)?) => {
        $(
            impl GlslType for $s {
                fn declare(name: &str) -> String {
                    format!(concat!($sg, " {}"), name)
                }
            }
        )*
        // Arrays of 16-byte vectors only: std140 gives an array of anything
        // smaller a stride of 16, which a Rust array of it does not have.
        $(
            impl GlslType for $v {
                fn declare(name: &str) -> String {
                    format!(concat!($vg, " {}"), name)
                }
            }
            impl<const N: usize> GlslType for [$v; N] {
                fn declare(name: &str) -> String {
                    format!(concat!($vg, " {}[{}]"), name, N)
                }
            }
        )*
    };
}

glsl_types! {
    single: f32 => "float", u32 => "uint", i32 => "int", [f32; 2] => "vec2", [f32; 3] => "vec3";
    arrays_too: [f32; 4] => "vec4", [u32; 4] => "uvec4",
}

/// The first line of a doc comment, trimmed (`""` for none).
pub fn first_doc_line(lines: &[&'static str]) -> &'static str {
    lines.first().map_or("", |line| line.trim())
}

/// A struct the shaders share: the struct as written (its attributes must
/// make it `#[repr(C)]` and `Pod`), with `Block` and `GlslType` for it.
/// Its members' docs become the GLSL's comments.
#[macro_export]
macro_rules! shared_block {
    (
        $(#[$attr:meta])*
        pub struct $name:ident {
            $(
                $(#[doc = $doc:literal])*
                pub $field:ident : $ty:ty
            ),* $(,)?
        }
    ) => {
        $(#[$attr])*
        pub struct $name {
            $(
                $(#[doc = $doc])*
                pub $field: $ty,
            )*
        }

        impl $crate::layout::Block for $name {
            const NAME: &'static str = stringify!($name);
            fn members() -> Vec<$crate::layout::Member> {
                vec![$(
                    $crate::layout::Member {
                        name: stringify!($field),
                        offset: ::core::mem::offset_of!($name, $field),
                        size: ::core::mem::size_of::<$ty>(),
                        declaration:
                            <$ty as $crate::layout::GlslType>::declare(stringify!($field)),
                        doc: $crate::layout::first_doc_line(&[$($doc),*]),
                    }
                ),*]
            }
        }

        impl $crate::layout::GlslType for $name {
            fn declare(name: &str) -> String {
                format!("{} {}", stringify!($name), name)
            }
        }

        impl<const N: usize> $crate::layout::GlslType for [$name; N] {
            fn declare(name: &str) -> String {
                format!("{} {}[{}]", stringify!($name), name, N)
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::shared_block! {
        #[repr(C)]
        #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct Inner {
            /// A position.
            ///
            /// More about it.
            pub at: [f32; 3],
            pub w: f32,
        }
    }

    crate::shared_block! {
        #[repr(C)]
        #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct Outer {
            pub count: [u32; 4],
            /// Each inner.
            pub inners: [Inner; 2],
        }
    }

    #[test]
    fn members_carry_offsets_declarations_and_docs() {
        let m = Outer::members();
        let names: Vec<_> = m.iter().map(|m| (m.name, m.offset)).collect();
        assert_eq!(names, [("count", 0), ("inners", 16)]);
        assert_eq!(m[0].declaration, "uvec4 count");
        assert_eq!(m[1].declaration, "Inner inners[2]");
        assert_eq!(m[1].size, 32);
        assert_eq!(Inner::members()[0].doc, "A position.");
        assert_eq!(
            Inner::glsl_struct(),
            "struct Inner {\n    vec3 at; // A position.\n    float w;\n};\n"
        );
    }
}
