//! Carries link directives only. Debian's `libshaderc_combined.a` does not
//! contain glslang, and `libshaderc.so` does not declare it, so anything that
//! links shaderc (the marcher binary, and its build script, which compiles the
//! shipped shaders) must also link glslang's and SPIRV-Tools' static archives.
//! A build script's link lines reach every artifact that depends on its crate,
//! build scripts included, which is why this lives in a crate of its own.
