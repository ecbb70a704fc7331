// The live preview of eq. 3 on the GPU: for every image pixel under a screen pixel and
// every caustic layer, S'_i = bilinear(S_i at H^-1(pixel centre)) * feather * (1 - mask),
// dL = sum alpha_i S'_i, rgb' = rgb + sum over layers dL * added_colour(rgb) -- the same
// arithmetic as the engine's projection::project and composite::LightSum -- then exposure,
// tone curve and the sRGB encoding for display. The data stay linear; only the display transform is applied here.

// One caustic layer.
struct L {
    // Inverse homography (image pixels, relative to `centre`, to the map's unit square), rows.
    m0: vec4<f32>,
    m1: vec4<f32>,
    m2: vec4<f32>,
    // centre.xy: the point the homography's input is taken relative to.
    centre: vec4<f32>,
    // alpha_1, alpha_2 (0 where the map is absent), feather, on_object (1 or 0).
    alpha: vec4<f32>,
    // tint rgb, black_level.
    tint: vec4<f32>,
    // map 1 width, height, map 2 width, height.
    map_sizes: vec4<f32>,
    // adds light (has a quad and is visible: 1/0), tint is white (1/0).
    flags: vec4<f32>,
};

struct U {
    // Framebuffer px of image (0, 0); framebuffer px per image px; supersampling n (n x n).
    view: vec4<f32>,
    // exposure multiplier, tone (0 clip, 1 roll-off), encode sRGB (1) or not (0), mode.
    display: vec4<f32>,
    // overlay rgb (display-referred), opacity (0: hidden).
    overlay: vec4<f32>,
    // image width, height, layers in use, raw linear output (1/0).
    sizes: vec4<f32>,
    // canvas background (display-referred rgb).
    bg: vec4<f32>,
    // image and mask texels per image pixel, x and y (1 unless the image exceeds the GPU's
    // texture limit and was uploaded reduced).
    texels: vec4<f32>,
    // Slot 0 is the selected layer (its mask is the overlay's).
    layers: array<L, 4>,
};

@group(0) @binding(0) var<uniform> u: U;
@group(0) @binding(1) var image_tex: texture_2d<f32>;
@group(0) @binding(2) var mask0_tex: texture_2d<f32>;
@group(0) @binding(3) var mask1_tex: texture_2d<f32>;
@group(0) @binding(4) var mask2_tex: texture_2d<f32>;
@group(0) @binding(5) var mask3_tex: texture_2d<f32>;
@group(0) @binding(6) var map01_tex: texture_2d<f32>;
@group(0) @binding(7) var map02_tex: texture_2d<f32>;
@group(0) @binding(8) var map11_tex: texture_2d<f32>;
@group(0) @binding(9) var map12_tex: texture_2d<f32>;
@group(0) @binding(10) var map21_tex: texture_2d<f32>;
@group(0) @binding(11) var map22_tex: texture_2d<f32>;
@group(0) @binding(12) var map31_tex: texture_2d<f32>;
@group(0) @binding(13) var map32_tex: texture_2d<f32>;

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
fn unit_coords(l: L, ix: i32, iy: i32) -> vec2<f32> {
    let p = vec3<f32>(f32(ix) + 0.5 - l.centre.x, f32(iy) + 0.5 - l.centre.y, 1.0);
    let w = dot(l.m2.xyz, p);
    if abs(w) < 1e-20 {
        return vec2<f32>(-1.0, -1.0);
    }
    let uv = vec2<f32>(dot(l.m0.xyz, p), dot(l.m1.xyz, p)) / w;
    if uv.x < 0.0 || uv.x > 1.0 || uv.y < 0.0 || uv.y > 1.0 {
        return vec2<f32>(-1.0, -1.0);
    }
    return uv;
}

// dL = sum alpha_i S'_i of layer l at image pixel (ix, iy), its mask's value there `mask`.
fn delta_l(l: L, map1: texture_2d<f32>, map2: texture_2d<f32>, ix: i32, iy: i32, mask: f32) -> f32 {
    if l.flags.x < 0.5 {
        return 0.0;
    }
    let uv = unit_coords(l, ix, iy);
    if uv.x < 0.0 {
        return 0.0;
    }
    var weight = feather_weight(uv, l.alpha.z);
    if l.alpha.w < 0.5 {
        weight = weight * (1.0 - clamp(mask, 0.0, 1.0));
    }
    var dl = 0.0;
    if l.alpha.x != 0.0 {
        let s = bilinear(map1, uv * l.map_sizes.xy, i32(l.map_sizes.x), i32(l.map_sizes.y));
        dl = dl + l.alpha.x * (s * weight);
    }
    if l.alpha.y != 0.0 {
        let s = bilinear(map2, uv * l.map_sizes.zw, i32(l.map_sizes.z), i32(l.map_sizes.w));
        dl = dl + l.alpha.y * (s * weight);
    }
    return dl;
}

// composite::added_colour, with layer l's tint.
fn added_colour(l: L, rgb_in: vec3<f32>) -> vec3<f32> {
    let rgb = max(rgb_in, vec3<f32>(0.0));
    let lum = dot(rgb, LUMA);
    let b = l.tint.w;
    var c: vec3<f32>;
    if lum >= b {
        c = rgb / lum;
    } else {
        c = (rgb + vec3<f32>(b - lum)) / b;
    }
    if l.flags.y < 0.5 {
        let t = c * l.tint.xyz;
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

// The light every layer adds at image pixel (ix, iy) of colour rgb: .rgb the light
// (each layer's dL times its colour from the photo's pixel, as composite::LightSum sums
// them), .a the sum of the dL.
fn layers_light(ix: i32, iy: i32, rgb: vec3<f32>) -> vec4<f32> {
    let t = texel(ix, iy);
    let n = i32(u.sizes.z);
    var acc = vec4<f32>(0.0);
    var dl = 0.0;
    if n > 0 {
        dl = delta_l(u.layers[0], map01_tex, map02_tex, ix, iy, textureLoad(mask0_tex, t, 0).r);
        if dl != 0.0 {
            acc = acc + vec4<f32>(dl * added_colour(u.layers[0], rgb), dl);
        }
    }
    if n > 1 {
        dl = delta_l(u.layers[1], map11_tex, map12_tex, ix, iy, textureLoad(mask1_tex, t, 0).r);
        if dl != 0.0 {
            acc = acc + vec4<f32>(dl * added_colour(u.layers[1], rgb), dl);
        }
    }
    if n > 2 {
        dl = delta_l(u.layers[2], map21_tex, map22_tex, ix, iy, textureLoad(mask2_tex, t, 0).r);
        if dl != 0.0 {
            acc = acc + vec4<f32>(dl * added_colour(u.layers[2], rgb), dl);
        }
    }
    if n > 3 {
        dl = delta_l(u.layers[3], map31_tex, map32_tex, ix, iy, textureLoad(mask3_tex, t, 0).r);
        if dl != 0.0 {
            acc = acc + vec4<f32>(dl * added_colour(u.layers[3], rgb), dl);
        }
    }
    return acc;
}

// The scene-referred value shown for image pixel (ix, iy) in the current mode; .a = alpha.
fn pixel_value(ix: i32, iy: i32) -> vec4<f32> {
    let px = textureLoad(image_tex, texel(ix, iy), 0);
    let mode = i32(u.display.w);
    if mode == 1 {
        return px;
    }
    if mode == 2 {
        let mask = textureLoad(mask0_tex, texel(ix, iy), 0).r;
        return vec4<f32>(vec3<f32>(mask), 1.0);
    }
    let light = layers_light(ix, iy, px.rgb);
    if mode == 3 {
        return vec4<f32>(vec3<f32>(light.a), 1.0);
    }
    if light.a == 0.0 && all(light.rgb == vec3<f32>(0.0)) {
        return px;
    }
    return vec4<f32>(px.rgb + light.rgb, px.a);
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
        let m = clamp(textureLoad(mask0_tex, texel(ix, iy), 0).r, 0.0, 1.0);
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
