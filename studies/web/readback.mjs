// Reading a WebGL2 renderer's image back in the page (vtkjs.mjs, niivue.mjs).
//
// The canvas holds 8 bits per channel. floatDefaultFramebuffer replaces the default framebuffer of
// the next WebGL2 context created by an RGBA32F one of the same size (every bind of framebuffer
// null binds it), so the image is the shader's float output, blended over the cleared background
// as the canvas would blend it: the shaders compute in float32 either way, and the read-back floor
// falls from 1/510 to float32's. What the canvas's 8-bit target does besides rounding is kept: its
// blending clamps the source to [0, 1], so a NaN (vtk.js's C / A where a ray's opacity rounds to 0,
// vtkVolumeFS.glsl: vec4(color.rgb / color.a, color.a)) reads as 0, and nothing exceeds 1.

// Makes every WebGL2 context created from now on draw into a float32 framebuffer of width x height
// in place of its default one; returns a function that reads that framebuffer back.
// clamp false: the raw float output (NaN still 0), for a renderer whose output exceeds 1 and whose
// adapter applies the canvas's clamp itself, knowing the blend (niivue_render.py).
export function floatDefaultFramebuffer(width, height, clamp = true) {
  let gl = null, fbo = null;
  const original = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, options) {
    const ctx = original.call(this, kind, options);
    if (kind !== 'webgl2' || !ctx || gl) return ctx;
    gl = ctx;
    if (!gl.getExtension('EXT_color_buffer_float')) throw new Error('no EXT_color_buffer_float: no float read-back');
    const bind = gl.bindFramebuffer.bind(gl);
    fbo = gl.createFramebuffer();
    bind(gl.FRAMEBUFFER, fbo);
    for (const [attachment, format] of [[gl.COLOR_ATTACHMENT0, gl.RGBA32F], [gl.DEPTH_STENCIL_ATTACHMENT, gl.DEPTH24_STENCIL8]]) {
      const rb = gl.createRenderbuffer();
      gl.bindRenderbuffer(gl.RENDERBUFFER, rb);
      gl.renderbufferStorage(gl.RENDERBUFFER, format, width, height);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, attachment, gl.RENDERBUFFER, rb);
    }
    gl.bindRenderbuffer(gl.RENDERBUFFER, null);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) !== gl.FRAMEBUFFER_COMPLETE) throw new Error('float framebuffer incomplete');
    gl.bindFramebuffer = (target, framebuffer) => bind(target, framebuffer ?? fbo);
    return gl;
  };
  const restore = () => { HTMLCanvasElement.prototype.getContext = original; };
  return () => {
    restore();
    if (!gl) throw new Error('the renderer created no WebGL2 context');
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    const out = new Float32Array(4 * width * height);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.FLOAT, out);
    return out.map((v) => (v > 0 ? (clamp ? Math.min(v, 1) : v) : 0));  // NaN > 0 is false
  };
}

export function canvasReadback(canvas, width, height) {
  return () => {
    const gl = canvas.getContext('webgl2');
    const bytes = new Uint8Array(4 * width * height);
    gl.bindFramebuffer(gl.READ_FRAMEBUFFER, null);
    gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, bytes);
    return Float32Array.from(bytes, (b) => b / 255);
  };
}

export function base64(floats) {
  const bytes = new Uint8Array(floats.buffer);
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}
