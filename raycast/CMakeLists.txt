# vrquad::raycast (scenes, cameras, casters) arrives with the casters issue; it will use quadrature/.
