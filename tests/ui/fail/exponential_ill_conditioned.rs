// The exponential update's f64 flow matrix must agree with the exact series:
// this stiff generator (‖Jh‖₁ ≈ 2·10¹³) is beyond what f64 scaling and squaring keeps.
activeinf::activeinf! {
    Motor {
        plant: {
            A: [[-3.7436e-5/2.6931e-4, 0.047163/2.6931e-4], [-0.047163/8.4e-4, -9.2435/8.4e-4]],
            B: [[0], [1/8.4e-4]],
            C: [[1, 0]],
        },
        embedding_order: 3,
        sample_time: 0.001,
        process_noise: { sigma: [0.01, 0.01], smoothness: 0.01 },
        observation_noise: { sigma: [0.1], smoothness: 0.01 },
        learning_rate: { perception: 1e4, action: 0.5 },
        integrator: exponential,
    }
}

fn main() {}
