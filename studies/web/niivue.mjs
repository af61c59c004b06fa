// NiiVue's volume rendering (its 3D "render" view) of a job from studies/adapters/niivue_render.py,
// inside the page that render_page.mjs serves. Only NiiVue's public API is used, as an application
// would: a NIfTI volume, a colormap of 256 entries, azimuth and elevation, the scale. What is
// measured is NiiVue's own ray caster (src/shader-srcs.ts, fragRenderShader; the files named are
// those of the source map in @niivue/niivue 0.69.0's build).
import { Niivue, NVImage, SLICE_TYPE } from '/node_modules/@niivue/niivue/dist/index.js';  // the bundle, no imports of its own
import { base64, canvasReadback, floatDefaultFramebuffer } from './readback.mjs';

export async function render(job) {
  const { width, height } = job;
  // Unclamped: NiiVue's output alpha A / 0.95 exceeds 1 past its early termination, and the canvas
  // clamps the blend's source, not its result (niivue_render.py does that).
  const readFloat = job.readback === 'float' ? floatDefaultFramebuffer(width, height, false) : null;
  const container = document.getElementById('view');
  const canvas = document.createElement('canvas');
  canvas.width = width, canvas.height = height;
  canvas.style.width = `${width}px`, canvas.style.height = `${height}px`;
  container.replaceChildren(canvas);
  // A transparent background, so that the framebuffer's alpha is NiiVue's own (the final blend,
  // SRC_ALPHA / ONE_MINUS_SRC_ALPHA, leaves a'^2 there: niivue_render.py takes the root).
  const nv = new Niivue({ isResizeCanvas: false, forceDevicePixelRatio: 1, backColor: [0, 0, 0, 0], logLevel: 'error',
                          show3Dcrosshair: false, isColorbar: false, isOrientCube: false, isRuler: false });
  await nv.attachToCanvas(canvas, false);  // no multisampling at the box's edges
  nv.addColormap('vrquad', job.colormap);
  const nifti = await (await fetch(job.volume)).arrayBuffer();
  const image = await NVImage.new(nifti, 'volume.nii', 'vrquad', 1.0, null, job.cal_min, job.cal_max, true);
  nv.addVolume(image);
  nv.setSliceType(SLICE_TYPE.RENDER);
  nv.setRenderAzimuthElevation(job.azimuth, job.elevation);
  // The view's half height is 0.8 furthestFromPivot / volScaleMultiplier (SceneRenderer.ts,
  // calculateMvpMatrix), centred on the pivot, the centre of the volume's extent.
  const pivot = nv.pivot3D;
  if (pivot.some((p, i) => Math.abs(p - job.pivot[i]) > 1e-6 * job.half_height))
    throw new Error(`NiiVue's pivot ${pivot} is not the box's centre ${job.pivot}`);
  nv.setScale(0.8 * nv.furthestFromPivot / job.half_height);

  const readback = readFloat ?? canvasReadback(canvas, width, height);
  const seconds = [];
  let pixels = null;
  for (let k = 0; k <= job.timed; ++k) {
    const t0 = performance.now();
    nv.drawScene();  // ends with gl.finish (NiiVue's drawScene)
    pixels = readback();
    seconds.push((performance.now() - t0) / 1000);
  }
  const gl = nv.gl;
  const report = {
    width, height, rgba: base64(pixels), render_seconds: Math.min(...seconds.slice(1)), timed_render_seconds: seconds.slice(1),
    first_render_seconds: seconds[0], readback: job.readback, furthest_from_pivot: nv.furthestFromPivot,
    gl_renderer: gl.getParameter(gl.getExtension('WEBGL_debug_renderer_info')?.UNMASKED_RENDERER_WEBGL ?? gl.RENDERER),
  };
  gl.getExtension('WEBGL_lose_context')?.loseContext();  // the page renders the next job too
  container.replaceChildren();
  return report;
}
