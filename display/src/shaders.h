#pragma once
// Internal: GLSL ES 3.00 sources. Variants are selected by #define lines prepended at build time.
// Camera frame everywhere (OpenCV: x right, y down, z forward; the camera at the origin).

namespace headbooth::display::detail::shaders {

inline constexpr const char* kVersion = "#version 300 es\nprecision highp float;\n";

/// Mesh vertex shader. UV_SPACE: position from the UV (irradiance pass of tsd), else projected.
inline constexpr const char* kMeshVs = R"(
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec4 aTangent;
uniform mat4 uModel;      // head frame -> camera frame (rigid)
uniform mat4 uProj;       // camera frame -> clip
out vec3 vPos;
out vec3 vNormal;
out vec2 vUv;
out vec4 vTangent;
void main() {
    vec4 p = uModel * vec4(aPos, 1.0);
    vPos = p.xyz;
    mat3 r = mat3(uModel);
    vNormal = r * aNormal;
    vTangent = vec4(r * aTangent.xyz, aTangent.w);
    vUv = aUv;
#ifdef UV_SPACE
    gl_Position = vec4(aUv * 2.0 - 1.0, 0.0, 1.0);
#else
    gl_Position = uProj * p;
#endif
}
)";

/// Lighting shared by the fragment shaders: Phong (Kán §3.4 [24]) with three lights fixed
/// in the camera frame. Colours in linear light; textures are sRGB and converted.
inline constexpr const char* kLighting = R"(
uniform vec3 uLightDir[3];    // unit, from the surface towards the light
uniform vec3 uLightColor[3];
uniform vec3 uAmbient;
uniform float uSpecular;
vec3 toLinear(vec3 c) { return pow(c, vec3(2.2)); }
vec3 toSrgb(vec3 c) { return pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)); }
vec3 diffuseLight(vec3 n) {
    vec3 e = uAmbient;
    for (int i = 0; i < 3; ++i) e += uLightColor[i] * max(dot(n, uLightDir[i]), 0.0);
    return e;
}
vec3 specularLight(vec3 n, vec3 v) {
    vec3 s = vec3(0.0);
    for (int i = 0; i < 3; ++i) {
        float nl = dot(n, uLightDir[i]);
        // Phong exponent 24 as x^16 · x^8: four multiplications instead of pow()'s exp2/log2,
        // which llvmpipe evaluates as polynomials (2 ms of CPU per 1280×720 frame).
        float x = max(dot(reflect(-uLightDir[i], n), v), 0.0);
        float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4;
        if (nl > 0.0) s += uLightColor[i] * (x8 * x8 * x8);
    }
    return uSpecular * s;
}
)";

/// Surface normal, optionally from the tangent-space normal map (R along +u, G along +v, B out).
inline constexpr const char* kNormal = R"(
uniform sampler2D uNormalMap;
vec3 surfaceNormal() {
    vec3 n = normalize(vNormal);
#ifdef NORMAL_MAP
    vec3 t = normalize(vTangent.xyz - n * dot(n, vTangent.xyz));
    vec3 b = cross(n, t) * vTangent.w;
    vec3 m = texture(uNormalMap, vUv).xyz * 2.0 - 1.0;
    n = normalize(t * m.x + b * m.y + n * m.z);
#endif
    return n;
}
)";

inline constexpr const char* kMeshFsHead = R"(
in vec3 vPos;
in vec3 vNormal;
in vec2 vUv;
in vec4 vTangent;
uniform sampler2D uAlbedo;
uniform sampler2D uIrradiance;
uniform float uIrradianceScale;
uniform vec3 uScatter;       // tsd: per-channel share of the blurred irradiance
out vec4 oColor;
)";

/// unlit / phong / normalmap / tsd composite (TSD_COMPOSITE) and the tsd normal atlas
/// (NORMAL_ATLAS: the normal-mapped surface normal in the head frame, drawn once per model in UV
/// space; PACKED stores it as n * 0.5 + 0.5 in RGBA8).
inline constexpr const char* kMeshFsMain = R"(
void main() {
#if defined(UNLIT)
    oColor = vec4(texture(uAlbedo, vUv).rgb, 1.0);
#elif defined(NORMAL_ATLAS)
  #ifdef PACKED
    oColor = vec4(surfaceNormal() * 0.5 + 0.5, 1.0);
  #else
    oColor = vec4(surfaceNormal(), 1.0);
  #endif
#else
    vec3 n = surfaceNormal();
    vec3 v = normalize(-vPos);
    vec3 albedo = toLinear(texture(uAlbedo, vUv).rgb);
  #if defined(TSD_COMPOSITE)
    vec3 t = texture(uIrradiance, vUv).rgb;  // sqrt(scale · E), see BLUR_DIVIDE
    vec3 e = mix(diffuseLight(n), t * t / uIrradianceScale, uScatter);
  #else
    vec3 e = diffuseLight(n);
  #endif
    oColor = vec4(toSrgb(albedo * e + specularLight(n, v)), 1.0);
#endif
}
)";

/// Full-screen triangle for the UV-space blur passes.
inline constexpr const char* kFullscreenVs = R"(
out vec2 vUv;
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    vUv = p;
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
)";

/// tsd irradiance in UV space, one texel per fragment: the head-frame normal of the normal atlas
/// turned into the camera frame, lit by the diffuse lights; premultiplied by coverage (alpha 0
/// where no triangle covers the texel). The lights are fixed to the camera, so this equals
/// rasterising the mesh in UV space with the rotated normals (GPU Gems 3 ch. 14's irradiance
/// texture) without drawing a single triangle per frame.
inline constexpr const char* kIrradianceFs = R"(
uniform sampler2D uNormals;
uniform mat3 uRotation;       // head frame -> camera frame
uniform float uIrradianceScale;
out vec4 oColor;
void main() {
    vec4 s = texelFetch(uNormals, ivec2(gl_FragCoord.xy), 0);
#ifdef PACKED
    vec3 n = uRotation * (s.xyz * 2.0 - 1.0);
#else
    vec3 n = uRotation * s.xyz;
#endif
    n *= inversesqrt(max(dot(n, n), 1e-12));
    oColor = vec4(diffuseLight(n) * uIrradianceScale, 1.0) * s.a;
}
)";

/// One axis of the separable Gaussian with per-channel widths. The blur is a normalised
/// convolution: the irradiance is premultiplied by coverage, and the second pass divides by the
/// blurred coverage (uDen, computed once per model with FROM_ALPHA), so uncovered texels carry
/// no weight and UV island borders neither darken nor bleed the background in.
inline constexpr const char* kBlurFs = R"(
in vec2 vUv;
uniform vec2 uStep;               // UV offset between taps
uniform vec3 uWeights[TAPS + 1];  // per channel, index |i|; TAPS is a compile-time constant
                                  // so the loop unrolls (llvmpipe runs it much faster)
uniform sampler2D uSrc;
#ifdef BLUR_DIVIDE
uniform sampler2D uDen;
#endif
out vec4 oColor;
void main() {
    vec3 sum = vec3(0.0);
    for (int i = -TAPS; i <= TAPS; ++i) {
        vec4 s = texture(uSrc, vUv + float(i) * uStep);
#ifdef FROM_ALPHA
        sum += uWeights[i < 0 ? -i : i] * s.a;
#else
        sum += uWeights[i < 0 ? -i : i] * s.rgb;
#endif
    }
#ifdef BLUR_DIVIDE
    // Stored as sqrt(scale · E): in an RGBA8 target, twice the precision in shadows.
    oColor = vec4(sqrt(sum / max(texture(uDen, vUv).rgb, vec3(1e-5))), 1.0);
#else
    oColor = vec4(sum, 1.0);
#endif
}
)";

/// Post-process anti-aliasing (FXAA, T. Lottes, NVIDIA 2009/2011, the "console" variant): the
/// luma of four bilinear fetches at the pixel's corners gives the local gradient; where the
/// contrast is an edge, the frame is averaged along the edge (perpendicular to the gradient),
/// two taps (a) or four (b), and b is kept unless it overshoots the neighbourhood's luma range
/// (then the edge is thin and a is safer). Low-contrast pixels keep their colour, so texture
/// detail inside the head stays sharp. Selects instead of branches: llvmpipe runs both sides of
/// a branch anyway. (Gradients from the four direct neighbours by texelFetch were tried: 10 %
/// cheaper, but a staircase step then sees the wrong direction and stays jagged.) uFrame is the
/// frame, same size and origin as the target.
inline constexpr const char* kFxaaFs = R"(
uniform sampler2D uFrame;
uniform vec2 uTexel;          // 1 / frame size
out vec4 oColor;
const float kSpan = 8.0;              // longest blend, pixels
const float kReduceMul = 1.0 / 8.0;
const float kReduceMin = 1.0 / 128.0;
const float kEdgeThreshold = 0.125;   // contrast relative to the local maximum luma
const float kEdgeThresholdMin = 0.0625;
float luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }
void main() {
    vec2 p = gl_FragCoord.xy * uTexel;
    vec3 m = texelFetch(uFrame, ivec2(gl_FragCoord.xy), 0).rgb;
    // Corners, GL orientation (+y up): north = +y.
    float nw = luma(texture(uFrame, p + vec2(-0.5, 0.5) * uTexel).rgb);
    float ne = luma(texture(uFrame, p + vec2(0.5, 0.5) * uTexel).rgb);
    float sw = luma(texture(uFrame, p + vec2(-0.5, -0.5) * uTexel).rgb);
    float se = luma(texture(uFrame, p + vec2(0.5, -0.5) * uTexel).rgb);
    float lm = luma(m);
    float lMin = min(lm, min(min(nw, ne), min(sw, se)));
    float lMax = max(lm, max(max(nw, ne), max(sw, se)));
    // Along the edge: the luma gradient (gx, gy) turned by 90°.
    float gx = (ne + se) - (nw + sw);
    float gy = (nw + ne) - (sw + se);
    vec2 dir = vec2(-gy, gx);
    float reduce = max((nw + ne + sw + se) * (0.25 * kReduceMul), kReduceMin);
    float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
    dir = clamp(dir * scale, vec2(-kSpan), vec2(kSpan)) * uTexel;
    vec3 a = 0.5 * (texture(uFrame, p + dir * (1.0 / 3.0 - 0.5)).rgb +
                    texture(uFrame, p + dir * (2.0 / 3.0 - 0.5)).rgb);
    vec3 b = 0.5 * a + 0.25 * (texture(uFrame, p - 0.5 * dir).rgb +
                               texture(uFrame, p + 0.5 * dir).rgb);
    float lb = luma(b);
    vec3 aa = (lb < lMin || lb > lMax) ? a : b;
    bool edge = lMax - lMin >= max(kEdgeThresholdMin, lMax * kEdgeThreshold);
    oColor = vec4(edge ? aa : m, 1.0);
}
)";

/// 2D overlay: pixel coordinates (origin top-left), solid colour, RGB image or glyph alpha.
inline constexpr const char* kSpriteVs = R"(
layout(location = 0) in vec2 aPos;
layout(location = 1) in vec2 aUv;
uniform vec2 uViewport;
out vec2 vUv;
void main() {
    vUv = aUv;
    gl_Position = vec4(aPos.x / uViewport.x * 2.0 - 1.0, 1.0 - aPos.y / uViewport.y * 2.0, 0.0, 1.0);
}
)";

inline constexpr const char* kSpriteFs = R"(
in vec2 vUv;
uniform sampler2D uTex;
uniform vec4 uColor;
uniform int uMode;   // 0 solid, 1 image * colour, 2 glyph alpha
out vec4 oColor;
void main() {
    if (uMode == 0) oColor = uColor;
    else if (uMode == 1) oColor = vec4(texture(uTex, vUv).rgb * uColor.rgb, uColor.a);
    else oColor = vec4(uColor.rgb, uColor.a * texture(uTex, vUv).r);
}
)";

}  // namespace headbooth::display::detail::shaders
