//! Service replies of any size: a reply over one UDP datagram (64 KB) is
//! fragmented like any sample and reaches its client, and the client's later
//! small replies still do (issue 27 item 6).

use crate::common::in_netns;
use ros2_client::{
    Context, ContextOptions, Message, Name, NodeName, NodeOptions, ServiceMapping, ServiceTypeName,
};
use serde::{Deserialize, Serialize};
use std::time::Duration;
use telecube_ros::data_qos;

#[derive(Debug, Clone, Serialize, Deserialize)]
struct SizeRequest {
    bytes: u32,
}
impl Message for SizeRequest {}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct SizeResponse {
    data: Vec<u8>,
}
impl Message for SizeResponse {}

#[test]
fn replies_over_one_datagram_arrive_and_so_do_the_next() {
    if !in_netns() {
        return;
    }
    let rt = tokio::runtime::Builder::new_multi_thread().enable_all().build().unwrap();
    rt.block_on(async {
        let context = |_: &str| Context::with_options(ContextOptions::new().domain_id(91)).unwrap();
        let mut server_node = context("server")
            .new_node(NodeName::new("/telecube", "sizes").unwrap(), NodeOptions::new())
            .unwrap();
        let mut client_node = context("client")
            .new_node(NodeName::new("/telecube", "asks").unwrap(), NodeOptions::new())
            .unwrap();
        let name = Name::new("/telecube", "sized").unwrap();
        let ty = ServiceTypeName::new("telecube_msgs", "Sized");
        let server = server_node
            .create_server::<SizeRequest, SizeResponse>(
                ServiceMapping::Enhanced,
                &name,
                &ty,
                data_qos(10),
                data_qos(10),
            )
            .unwrap();
        let client = client_node
            .create_client::<SizeRequest, SizeResponse>(
                ServiceMapping::Enhanced,
                &name,
                &ty,
                data_qos(10),
                data_qos(10),
            )
            .unwrap();
        tokio::spawn(server_node.spinner().unwrap().spin());
        tokio::spawn(client_node.spinner().unwrap().spin());
        tokio::spawn(async move {
            loop {
                let Ok((id, request)) = server.async_receive_request().await else { continue };
                let data = (0..request.bytes).map(|i| (i % 251) as u8).collect();
                let _ = server.async_send_response(id, SizeResponse { data }).await;
            }
        });
        tokio::time::timeout(Duration::from_secs(20), client.wait_for_service(&client_node))
            .await
            .expect("the server is found");
        for bytes in [1_000u32, 60_000, 70_000, 200_000, 1_000_000, 10] {
            let reply = tokio::time::timeout(
                Duration::from_secs(20),
                client.async_call_service(SizeRequest { bytes }),
            )
            .await
            .unwrap_or_else(|_| panic!("no reply of {bytes} bytes in 20 s"))
            .unwrap();
            assert_eq!(reply.data.len(), bytes as usize);
            assert!(reply.data.iter().enumerate().all(|(i, &b)| b == (i % 251) as u8));
            eprintln!("a reply of {bytes} bytes arrived");
        }
    });
}
