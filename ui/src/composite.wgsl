// The live preview of eq. 3 on the GPU: for every image pixel under a screen pixel,
// S'_i = bilinear(S_i at H^-1(pixel centre)) * feather * (1 - mask), dL = sum alpha_i S'_i,
// rgb' = rgb + dL * added_colour(rgb) -- the same arithmetic as the engine's
// projection::project and composite::composite -- then exposure, tone curve and the sRGB
// encoding for display. The data stay linear; only the display transform is applied here.

struct U {
    // Inverse homography (image pixels, relative to `centre`, to the map's unit square), rows.
    m0: vec4<f32>,
    m1: vec4<f32>,
    m2: vec4<f32>,
    // centre.xy: the point the homography's input is taken relative to.
    centre: vec4<f32>,
    // Framebuffer px of image (0, 0); framebuffer px per image px; supersampling n (n x n).
    view: vec4<f32>,
    // alpha_1, alpha_2 (0 where the map is absent), feather, on_object (1 or 0).
    alpha: vec4<f32>,
    // tint rgb, black_level.
    tint: vec4<f32>,
    // exposure multiplier, tone (0 clip, 1 roll-off), encode sRGB (1) or not (0), mode.
    display: vec4<f32>,
    // overlay rgb (display-referred), opacity (0: hidden).
    overlay: vec4<f32>,
    // image width, height, has quad (1/0), raw linear output (1/0).
    sizes: vec4<f32>,
    // map 1 width, height, map 2 width, height.
    map_sizes: vec4<f32>,
    // canvas background (display-referred rgb), tint is white (1/0).
    bg: vec4<f32>,
    // image and mask texels per image pixel, x and y (1 unless the image exceeds the GPU's
    // texture limit and was uploaded reduced).
    texels: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: U;
@group(0) @binding(1) var image_tex: texture_2d<f32>;
@group(0) @binding(2) var mask_tex: texture_2d<f32>;
@group(0) @binding(3) var map1_tex: texture_2d<f32>;
@group(0) @binding(4) var map2_tex: texture_2d<f32>;

const LUMA: vec3<f32> = vec3<f32>(0.2126, 0.7152, 0.0722);

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let x = f32(i32(i & 1u) * 4 - 1);
    let y = f32(i32(i >> 1u) * 4 - 1);
    return vec4<f32>(x, y, 0.0, 1.0);
}

fn load1(t: texture_2d<f32>, x: i32, y: i32, w: i32, h: i32) -> f32 {
    if x < 0 || y < 0 || x >= w || y >= h {
        return 0.0;
    }
    return textureLoad(t, vec2<i32>(x, y), 0).r;
}

// Plane::sample_bilinear: pixel centres at +0.5, zero outside.
fn bilinear(t: texture_2d<f32>, p: vec2<f32>, w: i32, h: i32) -> f32 {
    let f = p - vec2<f32>(0.5, 0.5);
    let i = floor(f);
    let tt = f - i;
    let x0 = i32(i.x);
    let y0 = i32(i.y);
    let a = load1(t, x0, y0, w, h);
    let b = load1(t, x0 + 1, y0, w, h);
    let c = load1(t, x0, y0 + 1, w, h);
    let d = load1(t, x0 + 1, y0 + 1, w, h);
    return (a * (1.0 - tt.x) + b * tt.x) * (1.0 - tt.y) + (c * (1.0 - tt.x) + d * tt.x) * tt.y;
}

fn feather_weight(uv: vec2<f32>, feather: f32) -> f32 {
    if feather <= 0.0 {
        return 1.0;
    }
    let e = min(min(uv.x, 1.0 - uv.x), min(uv.y, 1.0 - uv.y));
    let t = clamp(e / feather, 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// The map's unit-square coordinates of image pixel (ix, iy)'s centre; x < 0 when outside.
fn unit_coords(ix: i32, iy: i32) -> vec2<f32> {
    let p = vec3<f32>(f32(ix) + 0.5 - u.centre.x, f32(iy) + 0.5 - u.centre.y, 1.0);
    let w = dot(u.m2.xyz, p);
    if abs(w) < 1e-20 {
        return vec2<f32>(-1.0, -1.0);
    }
    let uv = vec2<f32>(dot(u.m0.xyz, p), dot(u.m1.xyz, p)) / w;
    if uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 {
        return vec2<f32>(-1.0, -1.0);
    }
    return uv;
}

// dL = sum alpha_i S'_i at image pixel (ix, iy).
fn delta_l(ix: i32, iy: i32, mask: f32) -> f32 {
    if u.sizes.z < 0.5 {
        return 0.0;
    }
    let uv = unit_coords(ix, iy);
    if uv.x < 0.0 {
        return 0.0;
    }
    var weight = feather_weight(uv, u.alpha.z);
    if u.alpha.w < 0.5 {
        weight = weight * (1.0 - clamp(mask, 0.0, 1.0));
    }
    var dl = 0.0;
    if u.alpha.x != 0.0 {
        let s = bilinear(map1_tex, uv * u.map_sizes.xy, i32(u.map_sizes.x), i32(u.map_sizes.y));
        dl = dl + u.alpha.x * (s * weight);
    }
    if u.alpha.y != 0.0 {
        let s = bilinear(map2_tex, uv * u.map_sizes.zw, i32(u.map_sizes.z), i32(u.map_sizes.w));
        dl = dl + u.alpha.y * (s * weight);
    }
    return dl;
}

// composite::added_colour.
fn added_colour(rgb_in: vec3<f32>) -> vec3<f32> {
    let rgb = max(rgb_in, vec3<f32>(0.0));
    let l = dot(rgb, LUMA);
    let b = u.tint.w;
    var c: vec3<f32>;
    if l >= b {
        c = rgb / l;
    } else {
        c = (rgb + vec3<f32>(b - l)) / b;
    }
    if u.bg.w < 0.5 {
        let t = c * u.tint.xyz;
        let lt = dot(t, LUMA);
        if lt > 0.0 {
            c = t / lt;
        }
    }
    return c;
}

fn rolloff(x: f32) -> f32 {
    let k = 0.8;
    if x <= k {
        return x;
    }
    return min(k + (1.0 - k) * (1.0 - exp(-(x - k) / (1.0 - k))), 1.0);
}

fn tone(v: vec3<f32>) -> vec3<f32> {
    let x = max(v * u.display.x, vec3<f32>(0.0));
    if u.display.y > 0.5 {
        return vec3<f32>(rolloff(x.r), rolloff(x.g), rolloff(x.b));
    }
    return min(x, vec3<f32>(1.0));
}

fn srgb_encode(v: vec3<f32>) -> vec3<f32> {
    let lo = v * 12.92;
    let hi = 1.055 * pow(v, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, v <= vec3<f32>(0.0031308));
}

fn srgb_decode(v: vec3<f32>) -> vec3<f32> {
    let lo = v / 12.92;
    let hi = pow((v + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, v <= vec3<f32>(0.04045));
}

// The texel of the image and mask textures that holds image pixel (ix, iy).
fn texel(ix: i32, iy: i32) -> vec2<i32> {
    let t = vec2<f32>(f32(ix) + 0.5, f32(iy) + 0.5) * u.texels.xy;
    let last = vec2<i32>(textureDimensions(image_tex)) - vec2<i32>(1, 1);
    return min(vec2<i32>(floor(t)), last);
}

// The scene-referred value shown for image pixel (ix, iy) in the current mode; .a = alpha.
fn pixel_value(ix: i32, iy: i32) -> vec4<f32> {
    let px = textureLoad(image_tex, texel(ix, iy), 0);
    let mask = textureLoad(mask_tex, texel(ix, iy), 0).r;
    let mode = i32(u.display.w);
    if mode == 1 {
        return px;
    }
    if mode == 2 {
        return vec4<f32>(vec3<f32>(mask), 1.0);
    }
    let dl = delta_l(ix, iy, mask);
    if mode == 3 {
        return vec4<f32>(vec3<f32>(dl), 1.0);
    }
    if dl == 0.0 {
        return px;
    }
    let rgb = px.rgb + dl * added_colour(px.rgb);
    return vec4<f32>(rgb, px.a);
}

// Display-referred (linear 0..1) colour of one sample point in image coordinates.
fn display_sample(p: vec2<f32>, screen: vec2<f32>) -> vec3<f32> {
    let w = i32(u.sizes.x);
    let h = i32(u.sizes.y);
    let ix = i32(floor(p.x));
    let iy = i32(floor(p.y));
    let bg = srgb_decode(u.bg.rgb);
    if p.x < 0.0 || p.y < 0.0 || ix >= w || iy >= h {
        return bg;
    }
    let v = pixel_value(ix, iy);
    var c = tone(v.rgb);
    if v.a < 1.0 {
        let check = (i32(floor(screen.x / 8.0)) + i32(floor(screen.y / 8.0))) % 2;
        let cb = select(vec3<f32>(0.18), vec3<f32>(0.36), check == 0);
        c = mix(cb, c, clamp(v.a, 0.0, 1.0));
    }
    if u.overlay.a > 0.0 && i32(u.display.w) != 2 {
        let m = clamp(textureLoad(mask_tex, texel(ix, iy), 0).r, 0.0, 1.0);
        c = mix(c, srgb_decode(u.overlay.rgb), u.overlay.a * m);
    }
    return c;
}

@fragment
fn fs_main(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    if u.sizes.w > 0.5 {
        // Raw linear composite, one framebuffer pixel per image pixel (tests, readback).
        let p = (frag.xy - u.view.xy) / u.view.z;
        return pixel_value(i32(floor(p.x)), i32(floor(p.y)));
    }
    let n = max(i32(u.view.w), 1);
    var acc = vec3<f32>(0.0);
    for (var j = 0; j < n; j = j + 1) {
        for (var i = 0; i < n; i = i + 1) {
            let off = (vec2<f32>(f32(i), f32(j)) + 0.5) / f32(n) - 0.5;
            let s = frag.xy + off;
            acc = acc + display_sample((s - u.view.xy) / u.view.z, s);
        }
    }
    var c = acc / f32(n * n);
    if u.display.z > 0.5 {
        c = srgb_encode(clamp(c, vec3<f32>(0.0), vec3<f32>(1.0)));
    }
    return vec4<f32>(c, 1.0);
}
