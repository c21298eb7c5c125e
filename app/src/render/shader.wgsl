// reachlab's one shader: a key light, a fill from the camera side and ambient for triangles;
// lines (normal = 0) and envelope dots are drawn in their own colour. Colours are linear; the target is sRGB.

struct Globals {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,
    // The camera's right vector, w = half the side of an envelope dot (cm); its up vector.
    right: vec4<f32>,
    up: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) color: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    var p = v.position;
    var n = v.normal;
    // A corner of a camera-facing dot (shader.rs, DOT_MARKER): spread it, and leave it unlit.
    if (n.z > 1.5) {
        p = p + (n.x * globals.right.xyz + n.y * globals.up.xyz) * globals.right.w;
        n = vec3<f32>(0.0, 0.0, 0.0);
    }
    out.clip = globals.view_proj * vec4<f32>(p, 1.0);
    out.world = p;
    out.normal = n;
    out.color = v.color;
    return out;
}

// Linear to sRGB (IEC 61966-2-1), for a target that does not encode by itself (light.w = 1).
fn encode(c: vec4<f32>) -> vec4<f32> {
    if (globals.light.w < 0.5) {
        return c;
    }
    let lo = c.rgb * 12.92;
    let hi = 1.055 * pow(c.rgb, vec3<f32>(1.0 / 2.4)) - 0.055;
    return vec4<f32>(select(hi, lo, c.rgb <= vec3<f32>(0.0031308)), c.a);
}

@fragment
fn fs_main(f: VertexOut) -> @location(0) vec4<f32> {
    if (dot(f.normal, f.normal) < 0.25) {
        return encode(f.color);
    }
    let n = normalize(f.normal);
    let l = normalize(globals.light.xyz);
    let v = normalize(globals.eye.xyz - f.world);
    let key = max(dot(n, l), 0.0);
    let fill = 0.35 * max(dot(n, v), 0.0);
    let h = normalize(l + v);
    let spec = 0.25 * pow(max(dot(n, h), 0.0), 32.0);
    let lit = f.color.rgb * (0.28 + 0.62 * key + fill) + vec3<f32>(spec);
    return encode(vec4<f32>(lit, f.color.a));
}
