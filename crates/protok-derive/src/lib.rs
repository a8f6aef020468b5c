//! `#[derive(Varyings)]`: the interpolation code for a struct of shader outputs.
//!
//! Stage: between the vertex (or geometry) stage and the fragment stage. Every field of the
//! struct is a value the rasterizer interpolates across a primitive. A field's type must
//! implement `protok::Lanes` (`f32`, `Vec2`, `Vec3`, `Vec4`, `[f32; N]`, `u32`, ...).
//!
//! Field attributes choose the interpolation qualifier, as in GLSL:
//! - none: perspective-correct (`smooth`), the default;
//! - `#[noperspective]`: linear in screen space;
//! - `#[flat]`: the value of the provoking vertex (the first vertex of the primitive).
//!
//! The macro implements `protok::Varyings`, generating field-by-field code so that the
//! compiler inlines interpolation into the rasterizer's loop.
use proc_macro::TokenStream;
use quote::quote;
use syn::{parse_macro_input, Data, DeriveInput, Fields};

#[derive(Clone, Copy, PartialEq)]
enum Mode {
    Perspective,
    NoPerspective,
    Flat,
}

/// Derives `protok::Varyings` for a struct whose fields implement `protok::Lanes`.
#[proc_macro_derive(Varyings, attributes(flat, noperspective))]
pub fn derive_varyings(input: TokenStream) -> TokenStream {
    let input = parse_macro_input!(input as DeriveInput);
    match expand(&input) {
        Ok(ts) => ts.into(),
        Err(e) => e.to_compile_error().into(),
    }
}

fn expand(input: &DeriveInput) -> syn::Result<proc_macro2::TokenStream> {
    let name = &input.ident;
    let (impl_g, ty_g, where_g) = input.generics.split_for_impl();
    let Data::Struct(data) = &input.data else {
        return Err(syn::Error::new_spanned(
            input,
            "Varyings can only be derived for structs",
        ));
    };
    let mut members = Vec::new();
    let mut types = Vec::new();
    let mut modes = Vec::new();
    let fields: Vec<&syn::Field> = match &data.fields {
        Fields::Named(f) => f.named.iter().collect(),
        Fields::Unnamed(f) => f.unnamed.iter().collect(),
        Fields::Unit => Vec::new(),
    };
    for (i, f) in fields.iter().enumerate() {
        let mut mode = Mode::Perspective;
        for a in &f.attrs {
            if a.path().is_ident("flat") {
                mode = Mode::Flat;
            } else if a.path().is_ident("noperspective") {
                mode = Mode::NoPerspective;
            }
        }
        let member = match &f.ident {
            Some(id) => syn::Member::Named(id.clone()),
            None => syn::Member::Unnamed(syn::Index::from(i)),
        };
        members.push(member);
        types.push(f.ty.clone());
        modes.push(mode);
    }

    let interp = members.iter().zip(&modes).map(|(m, mode)| match mode {
        Mode::Perspective => {
            quote! { #m: ::protok::Lanes::interpolate(&a.#m, &b.#m, &c.#m, w.perspective) }
        }
        Mode::NoPerspective => {
            quote! { #m: ::protok::Lanes::interpolate(&a.#m, &b.#m, &c.#m, w.linear) }
        }
        Mode::Flat => quote! { #m: a.#m },
    });
    let lerp = members.iter().zip(&modes).map(|(m, mode)| match mode {
        Mode::NoPerspective => quote! { #m: ::protok::Lanes::lerp(&a.#m, &b.#m, t_screen) },
        _ => quote! { #m: ::protok::Lanes::lerp(&a.#m, &b.#m, t) },
    });
    let flat_copy = members
        .iter()
        .zip(&modes)
        .filter(|(_, mode)| **mode == Mode::Flat)
        .map(|(m, _)| {
            quote! { self.#m = provoking.#m; }
        });
    let sub = members
        .iter()
        .map(|m| quote! { #m: ::protok::Lanes::sub(&self.#m, &other.#m) });
    let plane = members.iter().zip(&modes).map(|(m, mode)| match mode {
        Mode::Flat => quote! { #m: a0.#m },
        _ => quote! { #m: ::protok::Lanes::plane(&a0.#m, &dx.#m, &dy.#m, x, y) },
    });
    let unused_plane = quote! { let _ = (a0, dx, dy, x, y); };
    let count = types
        .iter()
        .map(|t| quote! { <#t as ::protok::Lanes>::COUNT });
    let count2 = count.clone();
    let write = members.iter().zip(&types).map(|(m, t)| {
        quote! {
            ::protok::Lanes::write_lanes(&self.#m, &mut out[at..at + <#t as ::protok::Lanes>::COUNT]);
            at += <#t as ::protok::Lanes>::COUNT;
        }
    });
    let read = members.iter().zip(&types).map(|(m, t)| {
        quote! {
            #m: {
                let v = <#t as ::protok::Lanes>::read_lanes(&lanes[at..at + <#t as ::protok::Lanes>::COUNT]);
                at += <#t as ::protok::Lanes>::COUNT;
                v
            }
        }
    });
    let mode_tokens = modes.iter().zip(&types).map(|(mode, t)| {
        let m = match mode {
            Mode::Perspective => quote! { ::protok::Interpolation::Perspective },
            Mode::NoPerspective => quote! { ::protok::Interpolation::NoPerspective },
            Mode::Flat => quote! { ::protok::Interpolation::Flat },
        };
        quote! { (#m, <#t as ::protok::Lanes>::COUNT) }
    });
    let zero_unused = if members.is_empty() {
        quote! { let _ = (a, b, c, w); }
    } else {
        quote! {}
    };
    let zero_unused_lerp = if members.is_empty() {
        quote! { let _ = (a, b, t, t_screen); }
    } else {
        quote! {}
    };
    let unused_rw = if members.is_empty() {
        quote! { let _ = (&mut at, &out); }
    } else {
        quote! {}
    };
    let unused_rd = if members.is_empty() {
        quote! { let _ = (&mut at, lanes); }
    } else {
        quote! {}
    };
    let unused_flat = if modes.iter().all(|m| *m != Mode::Flat) {
        quote! { let _ = provoking; }
    } else {
        quote! {}
    };
    let unused_sub = if members.is_empty() {
        quote! { let _ = other; }
    } else {
        quote! {}
    };
    Ok(quote! {
        #[automatically_derived]
        impl #impl_g ::protok::Varyings for #name #ty_g #where_g {
            const LANES: usize = 0 #( + #count )*;
            const LAYOUT: &'static [(::protok::Interpolation, usize)] = &[#( #mode_tokens ),*];
            #[inline(always)]
            fn interpolate(a: &Self, b: &Self, c: &Self, w: &::protok::Weights) -> Self {
                #zero_unused
                #[allow(clippy::needless_update)]
                Self { #( #interp ),* }
            }
            #[inline(always)]
            fn lerp(a: &Self, b: &Self, t: f32, t_screen: f32) -> Self {
                #zero_unused_lerp
                let _ = t_screen;
                Self { #( #lerp ),* }
            }
            #[inline(always)]
            fn copy_flat(&mut self, provoking: &Self) {
                #unused_flat
                #( #flat_copy )*
            }
            #[inline(always)]
            fn difference(&self, other: &Self) -> Self {
                #unused_sub
                Self { #( #sub ),* }
            }
            #[inline(always)]
            fn plane(a0: &Self, dx: &Self, dy: &Self, x: f32, y: f32) -> Self {
                #unused_plane
                #[allow(clippy::needless_update)]
                Self { #( #plane ),* }
            }
            fn write_lanes(&self, out: &mut [f32]) {
                let mut at = 0usize;
                #unused_rw
                #( #write )*
            }
            fn read_lanes(lanes: &[f32]) -> Self {
                let mut at = 0usize;
                #unused_rd
                let _ = 0 #( + #count2 )*;
                Self { #( #read ),* }
            }
        }
    })
}
