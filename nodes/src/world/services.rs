//! The world node's services, from one table: each request becomes a
//! [`Command`] for the tick loop, which answers it between ticks.

use anyhow::Result;
use ros2_client::{Node, ServiceMapping, ServiceTypeName};
use telecube_msgs::{
    ResetRequest, ResetResponse, StepRequest, StepResponse, TriggerRequest, TriggerResponse,
};
use telecube_ros::{data_qos, NodeShell};
use tokio::sync::{mpsc, oneshot};

/// A request from a service, answered once the world loop has acted on it.
pub enum Command {
    Pause(oneshot::Sender<TriggerResponse>),
    Resume(oneshot::Sender<TriggerResponse>),
    Step(u32, oneshot::Sender<StepResponse>),
    Reset(ResetRequest, oneshot::Sender<ResetResponse>),
}

/// Name under the node (`~/name`), package and service type: what
/// docs/NODES.md lists.
pub const SERVICES: [(&str, &str, &str); 4] = [
    ("pause", "std_srvs", "Trigger"),
    ("resume", "std_srvs", "Trigger"),
    ("step", "telecube_msgs", "Step"),
    ("reset", "telecube_msgs", "Reset"),
];

/// Serves every service of [`SERVICES`]; their commands arrive on the receiver.
pub fn serve_all(node: &mut Node, shell: &NodeShell) -> Result<mpsc::UnboundedReceiver<Command>> {
    let (tx, rx) = mpsc::unbounded_channel();
    for (name, package, ty) in SERVICES {
        let c = tx.clone();
        match name {
            "pause" => {
                serve::<TriggerRequest, TriggerResponse>(node, shell, (name, package, ty), c, |_, r| {
                    Command::Pause(r)
                })
            }
            "resume" => {
                serve::<TriggerRequest, TriggerResponse>(node, shell, (name, package, ty), c, |_, r| {
                    Command::Resume(r)
                })
            }
            "step" => serve::<StepRequest, StepResponse>(node, shell, (name, package, ty), c, |q, r| {
                Command::Step(q.ticks.max(1), r)
            }),
            _ => serve::<ResetRequest, ResetResponse>(node, shell, (name, package, ty), c, Command::Reset),
        }?;
    }
    Ok(rx)
}

/// Serves one service: each request becomes a [`Command`] and waits for its answer.
fn serve<Req, Resp>(
    node: &mut Node,
    shell: &NodeShell,
    (name, package, ty): (&str, &str, &str),
    commands: mpsc::UnboundedSender<Command>,
    make: fn(Req, oneshot::Sender<Resp>) -> Command,
) -> Result<()>
where
    Req: ros2_client::Message + Clone + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let full = shell.private(name)?;
    let server = node
        .create_server::<Req, Resp>(
            ServiceMapping::Enhanced,
            &full,
            &ServiceTypeName::new(package, ty),
            data_qos(10),
            data_qos(10),
        )
        .map_err(|e| anyhow::anyhow!("creating service {full}: {e:?}"))?;
    tokio::spawn(async move {
        loop {
            let Ok((id, request)) = server.async_receive_request().await else { continue };
            let (tx, rx) = oneshot::channel();
            if commands.send(make(request, tx)).is_err() {
                return;
            }
            if let Ok(response) = rx.await {
                let _ = server.async_send_response(id, response).await;
            }
        }
    });
    Ok(())
}
