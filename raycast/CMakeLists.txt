# vrquad::raycast (fields, transfer functions, cameras, casters, OpenEXR images) arrives with the
# casters issue; it will use quadrature/ and nothing in quadrature/ will use it.
find_package(OpenEXR 3 CONFIG REQUIRED)
