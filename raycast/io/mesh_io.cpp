#include "mesh_io.hpp"

#include <cstdio>
#include <stdexcept>

#include "image_io.hpp"

namespace vrquad {

void write_vtu(const std::filesystem::path& file, const Tetrahedra& mesh, const std::string& array) {
  if (array.empty() || array.find_first_of("<>&\"' ") != std::string::npos)
    throw std::invalid_argument("vrquad::write_vtu: the array name must be non-empty, without spaces, quotes, <, > or &: '" + array +
                                "'");
  std::string out;
  out.reserve(64 * mesh.points().size() + 48 * mesh.tets().size());
  char buf[96];
  const auto number = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.17g ", v);
    out += buf;
  };
  out += "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"" +
         std::to_string(mesh.points().size()) + "\" NumberOfCells=\"" + std::to_string(mesh.tets().size()) + "\">\n";
  out += "<PointData Scalars=\"" + array + "\">\n<DataArray type=\"Float64\" Name=\"" + array + "\" format=\"ascii\">\n";
  for (const double v : mesh.values()) number(v);
  out += "\n</DataArray>\n</PointData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : mesh.points()) number(p.x()), number(p.y()), number(p.z()), out += '\n';
  out += "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : mesh.tets()) out += std::to_string(t[0]) + ' ' + std::to_string(t[1]) + ' ' + std::to_string(t[2]) + ' ' + std::to_string(t[3]) + '\n';
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  for (std::size_t k = 1; k <= mesh.tets().size(); ++k) out += std::to_string(4 * k) + (k % 16 ? ' ' : '\n');
  out += "\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t k = 1; k <= mesh.tets().size(); ++k) out += k % 32 ? "10 " : "10\n";
  out += "\n</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  write_file_atomic(file, out);
}

}  // namespace vrquad
