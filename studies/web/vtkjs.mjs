// vtk.js's volume rendering of a job from studies/adapters/vtkjs_render.py, inside the page that
// render_page.mjs serves. Only vtk.js's public API is used, as an application would; what is
// measured is vtk.js's own ray caster (Rendering/OpenGL/glsl/vtkVolumeFS.glsl.js, applyBlend).
//
// Read-back (readback.mjs): job.readback "float", an RGBA32F framebuffer in place of the canvas's,
// or "canvas", its 8 bits.
import '@kitware/vtk.js/Rendering/OpenGL/Profiles/Volume.js';  // WebGL only (Rendering/Profiles/Volume.js adds WebGPU's)
import vtkOpenGLRenderWindow from '@kitware/vtk.js/Rendering/OpenGL/RenderWindow.js';
import vtkRenderWindow from '@kitware/vtk.js/Rendering/Core/RenderWindow.js';
import vtkRenderWindowInteractor from '@kitware/vtk.js/Rendering/Core/RenderWindowInteractor.js';
import vtkRenderer from '@kitware/vtk.js/Rendering/Core/Renderer.js';
import vtkVolume from '@kitware/vtk.js/Rendering/Core/Volume.js';
import vtkVolumeMapper from '@kitware/vtk.js/Rendering/Core/VolumeMapper.js';
import vtkColorTransferFunction from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction.js';
import vtkPiecewiseFunction from '@kitware/vtk.js/Common/DataModel/PiecewiseFunction.js';
import vtkImageData from '@kitware/vtk.js/Common/DataModel/ImageData.js';
import vtkDataArray from '@kitware/vtk.js/Common/Core/DataArray.js';
import { base64, canvasReadback, floatDefaultFramebuffer } from './readback.mjs';

export async function render(job) {
  const { width, height } = job;
  const readFloat = job.readback === 'float' ? floatDefaultFramebuffer(width, height) : null;
  const volume = new Float32Array(await (await fetch(job.volume)).arrayBuffer());
  if (volume.length !== job.dims[0] * job.dims[1] * job.dims[2]) throw new Error(`volume has ${volume.length} samples`);

  const image = vtkImageData.newInstance({ origin: job.origin, spacing: job.spacing });
  image.setDimensions(job.dims);
  image.getPointData().setScalars(vtkDataArray.newInstance({ name: 's', numberOfComponents: 1, values: volume }));

  const opacity = vtkPiecewiseFunction.newInstance();
  opacity.setNodes(job.opacity.s.map((x, i) => ({ x, y: job.opacity.alpha[i], midpoint: 0.5, sharpness: 0 })));
  const color = vtkColorTransferFunction.newInstance();
  color.setNodes(job.color.s.map((x, i) => ({ x, r: job.color.rgb[0][i], g: job.color.rgb[1][i], b: job.color.rgb[2][i],
                                             midpoint: 0.5, sharpness: 0 })));

  const mapper = vtkVolumeMapper.newInstance();
  mapper.setInputData(image);
  mapper.setAutoAdjustSampleDistances(false);
  mapper.setSampleDistance(job.sample_distance);
  const actor = vtkVolume.newInstance();
  actor.setMapper(mapper);
  const property = actor.getProperty();
  property.setRGBTransferFunction(0, color);
  property.setScalarOpacity(0, opacity);
  property.setScalarOpacityUnitDistance(0, job.opacity_unit_distance);
  property.setInterpolationTypeToLinear();
  property.setShade(false);

  const renderer = vtkRenderer.newInstance();
  renderer.setBackground(0, 0, 0, 0);
  renderer.addVolume(actor);
  const renderWindow = vtkRenderWindow.newInstance();
  renderWindow.addRenderer(renderer);
  const glWindow = vtkOpenGLRenderWindow.newInstance();
  renderWindow.addView(glWindow);
  const container = document.getElementById('view');
  glWindow.setContainer(container);
  glWindow.setSize(width, height);
  const interactor = vtkRenderWindowInteractor.newInstance();  // the mapper asks it whether a render is interactive
  interactor.setView(glWindow);
  interactor.initialize();

  const cam = renderer.getActiveCamera();
  const v = job.camera;
  cam.setParallelProjection(v.parallel);
  if (v.parallel) cam.setParallelScale(v.scale);
  else cam.setViewAngle(v.angle);
  cam.setPosition(...v.position);
  cam.setFocalPoint(...v.focal_point);
  cam.setViewUp(...v.up);
  cam.setClippingRange(v.near, v.far);

  const readback = readFloat ?? canvasReadback(glWindow.getCanvas(), width, height);
  // The first render compiles the shaders and uploads the textures: that is setup. The job.timed
  // renders after it are timed, each to a finished image (gl.finish through the read-back's
  // readPixels, which waits for the GPU).
  const seconds = [];
  let pixels = null;
  for (let k = 0; k <= job.timed; ++k) {
    const t0 = performance.now();
    renderWindow.render();
    pixels = readback();
    seconds.push((performance.now() - t0) / 1000);
  }
  const gl = glWindow.getContext();
  const info = gl.getExtension('WEBGL_debug_renderer_info');
  const report = {
    width, height, rgba: base64(pixels), render_seconds: Math.min(...seconds.slice(1)), timed_render_seconds: seconds.slice(1),
    first_render_seconds: seconds[0], readback: job.readback, sample_distance: mapper.getSampleDistance(),
    opacity_texture_width: mapper.getOpacityTextureWidth(), color_texture_width: mapper.getColorTextureWidth(),
    gl_renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
  };
  // The page renders the next job too (render_page.mjs): release this one's objects and context.
  interactor.delete();
  renderWindow.delete();
  glWindow.delete();
  gl.getExtension('WEBGL_lose_context')?.loseContext();
  container.replaceChildren();
  return report;
}
