// Light pass: an orthographic view along the light over the scene's
// bounding sphere (uLightMatrix; clip z grows away from the light).
uniform mat4 uLightMatrix;
uniform mat4 uModel;
in vec3 aPosition;
out vec3 vMeshPosition;

void main() {
    vMeshPosition = aPosition;
    gl_Position = uLightMatrix * (uModel * vec4(aPosition, 1.0));
}
